"""The type stubs of the native module match the built module
(mypy.stubtest, as pydantic-core checks its stubs), and the package
type-checks against them."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest

PKG = pathlib.Path(__file__).resolve().parents[1] / "uavtrack"


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          timeout=600, cwd=str(pathlib.Path(__file__).parent))


def test_stubtest_native_module():
    pytest.importorskip("mypy")
    p = _run("mypy.stubtest", "uavtrack._uavtrack")
    assert p.returncode == 0, p.stdout + p.stderr


def test_package_type_checks():
    """The installed package (PEP 561, `py.typed`) type-checks against the
    stubs of its native module."""
    pytest.importorskip("mypy")
    p = _run("mypy", "--ignore-missing-imports", "--no-incremental", "-p", "uavtrack")
    assert p.returncode == 0, p.stdout + p.stderr


def test_the_core_package_type_checks_strictly():
    """``mypy --strict`` accepts the package's own modules (the Stone Soup
    adapter subclasses Stone Soup's untyped classes and is left out)."""
    pytest.importorskip("mypy")
    p = _run("mypy", "--strict", "--ignore-missing-imports", "--no-incremental",
             "-m", "uavtrack", "-m", "uavtrack._api", "-m", "uavtrack._errors")
    assert p.returncode == 0, p.stdout + p.stderr


def test_solver_names_are_literal_types():
    """The solver keyword is a Literal of SOLVERS: a misspelt name is a type
    error."""
    pytest.importorskip("mypy")
    import typing

    import uavtrack

    assert set(typing.get_args(uavtrack.SolverName)) == set(uavtrack.SOLVERS)
    code = 'import uavtrack\nuavtrack.plan("paper", "multstart")\n'
    p = subprocess.run([sys.executable, "-m", "mypy", "--ignore-missing-imports", "-c", code],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 1 and "multstart" in p.stdout, p.stdout
