"""Shared fixtures: the command-line binary (for agreement tests) and small
scenarios."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
from typing import Any, List

import pytest

import uavtrack

REPO = pathlib.Path(__file__).resolve().parents[2]


def _cli_path() -> pathlib.Path:
    env = os.environ.get("UAVTRACK_BIN")
    if env:
        return pathlib.Path(env)
    return REPO / "target" / "release" / "uavtrack"


@pytest.fixture(scope="session")
def cli() -> Any:
    """Runs the `uavtrack` binary with the arguments (anything with a
    `str`: flags, numbers, paths); returns the completed process."""
    path = _cli_path()
    if not path.exists():
        pytest.skip(f"the uavtrack binary is not built ({path}); run `cargo build --release`")

    def run(*args: Any, check: bool = True) -> subprocess.CompletedProcess:
        argv = [str(a) for a in args]
        p = subprocess.run([str(path), *argv], capture_output=True, text=True, timeout=600)
        if check and p.returncode != 0:
            raise AssertionError(f"uavtrack {' '.join(argv)} failed: {p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def cli_json(cli: Any) -> Any:
    """Runs the binary with `--json` and parses its output."""

    def run(*args: Any) -> Any:
        return json.loads(cli(*args, "--json").stdout)

    return run


@pytest.fixture()
def paper() -> uavtrack.Scenario:
    return uavtrack.Scenario.preset("paper")


def read_csv(path: pathlib.Path) -> List[dict]:
    import csv

    with open(path, newline="") as f:
        return list(csv.DictReader(f))
