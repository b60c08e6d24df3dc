# The handbook as a site: `make docs` builds it into site/ (git-ignored).
site_name: labyrinth-agent
docs_dir: docs
site_dir: site
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
nav:
  - Home: index.md
  - World: world.md
  - Boards: boards.md
  - Environments: envs.md
  - Examples: examples.md
  - Vision: vision.md
  - Planners: planners.md
  - Control: control.md
  - Sim to real: sim2real.md
  - Learning: learning.md
  - Experiments: experiments.md
  - Benchmarks: benchmarks.md
  - Robustness: robustness.md
  - Design: design.md
not_in_nav: |
  results/*.md
