# Two commands a newcomer needs: `make run` and `make test`. Each creates .venv when missing.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test lint bench docs figures tensorboard notebook clean

$(STAMP): setup.cfg pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -e ".[dev,mpc]"
	touch $(STAMP)

run: $(STAMP)
	$(PY) -m experiments.run +planner=convex

test: $(STAMP)
	$(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(PY) -m experiments.bench sim

# The handbook (docs/*.md) as a site in site/
docs: $(STAMP)
	$(VENV)/bin/mkdocs build --strict

# Every picture in docs/ made anew from the current code
figures: $(STAMP)
	$(PY) -m experiments.docs_figures --out docs

tensorboard: $(STAMP)
	mkdir -p outputs multirun
	$(VENV)/bin/tensorboard --logdir_spec runs:outputs,sweeps:multirun

# Opens notebooks/analysis.ipynb in JupyterLab (installs the optional [notebook] extra once).
# As root (a container): make notebook NOTEBOOK_ARGS=--allow-root
NOTEBOOK_ARGS ?=
notebook: $(STAMP)
	$(VENV)/bin/jupyter-lab --version >/dev/null 2>&1 || $(PY) -m pip install --quiet -e ".[notebook]"
	$(VENV)/bin/jupyter lab notebooks/ $(NOTEBOOK_ARGS)

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .ruff_cache site
