"""The commands of experiments/ import libraries only, never another command.

An entry point is a module of ``experiments/`` run with ``python -m experiments.<name>``: it
defines ``main`` or has an ``if __name__ == "__main__":`` block. Its library half lives in a
module of its own (``runner``, ``training``, ``results``, ``tensorboard``, ``faults``, ...) that
anyone may import; no module of ``experiments/`` imports an entry point, at module level or
inside a function. Running a command by its module name (a subprocess, or
``importlib.import_module`` with a name held in a string, as ``bench`` dispatches its
benchmarks) is not an import and is allowed.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "experiments"


def _is_main_guard(node: ast.stmt) -> bool:
    """``if __name__ == "__main__":`` (either side of the ``==``)."""
    if not isinstance(node, ast.If) or not isinstance(node.test, ast.Compare):
        return False
    test = node.test
    if len(test.ops) != 1 or not isinstance(test.ops[0], ast.Eq):
        return False
    sides = [test.left, test.comparators[0]]
    names = [s.id for s in sides if isinstance(s, ast.Name)]
    texts = [s.value for s in sides if isinstance(s, ast.Constant)]
    return names == ["__name__"] and texts == ["__main__"]


def is_entry_point(tree: ast.Module) -> bool:
    """A module that defines ``main`` or runs as ``__main__``."""
    return any((isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef) and n.name == "main")
               or _is_main_guard(n) for n in tree.body)


def imported_modules(tree: ast.Module, package: str, modules: set[str], here: str
                     ) -> list[tuple[int, str]]:
    """``(line, module)`` of every import of a module of ``package`` anywhere in ``tree``
    (functions included): ``import package.x``, ``from package.x import y``, ``from package
    import x`` (when ``x`` is a module of it, one of ``modules``) and their relative forms.

    Args:
        tree: the parsed importer.
        package: the package's name, e.g. ``experiments``.
        modules: the package's module names (without the package).
        here: the importer's own module name (without the package).
    """
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == package and len(parts) > 1:
                    out.append((node.lineno, parts[1]))
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: inside the package (one level: the package itself)
                base = [package] if node.level == 1 else []
                parts = base + (node.module.split(".") if node.module else [])
            else:
                parts = (node.module or "").split(".")
            if not parts or parts[0] != package:
                continue
            if len(parts) > 1:
                out.append((node.lineno, parts[1]))
            else:
                out += [(node.lineno, a.name) for a in node.names if a.name in modules]
    return [(line, m) for line, m in out if m != here]


def entry_point_imports(folder: Path) -> tuple[set[str], list[str]]:
    """The entry points of the package in ``folder`` and every import of one, as
    ``"<importer>.py:<line> imports the entry point <package>.<name>"``."""
    package = folder.name
    trees = {p.stem: ast.parse(p.read_text(encoding="utf-8"), filename=str(p))
             for p in sorted(folder.glob("*.py"))}
    entries = {name for name, tree in trees.items()
               if name != "__init__" and is_entry_point(tree)}
    problems = []
    for name, tree in trees.items():
        for line, module in imported_modules(tree, package, set(trees), name):
            if module in entries:
                problems.append(f"{package}/{name}.py:{line} imports the entry point "
                                f"{package}.{module}")
    return entries, problems


def test_no_module_of_experiments_imports_an_entry_point():
    entries, problems = entry_point_imports(PACKAGE)
    # the commands are found, the libraries are not taken for commands
    assert {"run", "train", "plan", "report", "report_training", "figures", "bench",
            "bench_robustness", "checkpoint"} <= entries
    assert not entries & {"runner", "training", "results", "tensorboard", "faults",
                          "evaluation", "stats", "io", "config", "charts", "callbacks"}
    assert not problems, "an entry point is imported (import its library instead):\n" + \
        "\n".join(problems)


@pytest.mark.parametrize("source, found", [
    ("from pkg.cmd import helper\n", True),
    ("def f():\n    from pkg import cmd\n    return cmd\n", True),
    ("import pkg.cmd as c\n", True),
    ("from . import cmd\n", True),
    ("from .cmd import helper\n", True),
    ("from pkg import lib\nfrom pkg.lib import helper\n", False),
    ("import importlib\nmod = importlib.import_module('pkg.cmd')\n", False),
    ("import subprocess\nsubprocess.run(['python', '-m', 'pkg.cmd'])\n", False),
])
def test_the_check_finds_imports_of_a_command_anywhere(tmp_path, source, found):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "cmd.py").write_text("def helper():\n    pass\n\n\nif __name__ == '__main__':\n"
                                "    helper()\n")
    (pkg / "lib.py").write_text("def helper():\n    pass\n")
    (pkg / "user.py").write_text(source)
    entries, problems = entry_point_imports(pkg)
    assert entries == {"cmd"}
    assert bool(problems) == found
    if found:
        assert problems[0].startswith("pkg/user.py:") and problems[0].endswith("pkg.cmd")
