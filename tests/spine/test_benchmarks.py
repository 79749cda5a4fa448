"""The benchmarks (``benchmarks/*.py``) are not run by the suite — they print figures and need
the shared data or minutes of compute — but each must still import against the current package
and build its command line: a renamed function or argument breaks them here, not in a user's run."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).resolve().parents[2] / "benchmarks").glob("bench_*.py"))


def test_the_benchmarks_folder_holds_the_benchmarks():
    assert len(BENCHMARKS) >= 25


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: p.stem)
def test_a_benchmark_imports_and_prints_its_help(path, monkeypatch, capsys):
    monkeypatch.syspath_prepend(str(path.parent))  # benchmarks import each other's helpers
    spec = importlib.util.spec_from_file_location(f"benchmark_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(sys, "argv", [path.name, "--help"])
    with pytest.raises(SystemExit) as exit_info:
        module.main()
    assert exit_info.value.code == 0
    assert "usage:" in capsys.readouterr().out


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: p.stem)
def test_every_package_name_a_benchmark_imports_exists(path):
    """Benchmarks import most of the package inside ``main`` (after ``--help``): each ``from
    meshae.X import Y`` anywhere in the file must name a module and an attribute that exist."""
    import ast
    import importlib

    missing = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "meshae":
            module = importlib.import_module(node.module)
            missing += [f"{node.module}.{alias.name}" for alias in node.names
                        if not hasattr(module, alias.name)
                        and importlib.util.find_spec(f"{node.module}.{alias.name}") is None]
    assert not missing, f"{path.name} imports names the package no longer has: {missing}"
