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
