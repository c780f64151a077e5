#!/usr/bin/env bash
# Every test of the repository, in one command:
#
#   1. the Rust workspace's tests (`cargo test --release --workspace`);
#   2. the Python package's: a virtual environment (default `.venv-test/`,
#      or $UAVTRACK_TEST_VENV) with the pinned test dependencies of
#      `python/requirements-test.txt`, the package built from source with
#      maturin (`pip install ./python`), then pytest on `python/tests/`
#      (agreement with the CLI binary, errors, pickling, GIL release,
#      Ctrl-C, Dask, Stone Soup, the type stubs via mypy.stubtest), with the
#      ROS 2 packages of `python/requirements-ros.txt` for the ROS nodes'
#      tests (each in a fresh loopback-only network namespace: needs root
#      for `unshare -n`; UAVTRACK_REQUIRE_ROS=0 lets them skip instead).
#
# Needs the Rust toolchain and CPython >= 3.9 with pip ($PYTHON, default
# python3); everything else comes from crates.io and PyPI.
# `scripts/test.sh --python` skips step 1 (the CLI binary is still built).
set -euo pipefail
cd "$(dirname "$0")/.."

t0=$(date +%s)
# `cargo test` also builds the CLI binary (target/release/uavtrack) that the
# Python agreement tests compare with, with the tests' features (a separate
# `cargo build` would rebuild the workspace with other features).
if [ "${1:-}" = "--python" ]; then
    cargo test --release --workspace --no-run
else
    echo "== Rust: cargo test --release --workspace"
    cargo test --release --workspace
fi
t1=$(date +%s)

echo "== Python: virtual environment, package build, pytest"
PY="${PYTHON:-python3}"
VENV="${UAVTRACK_TEST_VENV:-.venv-test}"
if [ ! -x "$VENV/bin/python" ]; then
    if ! "$PY" -m venv "$VENV"; then
        rm -rf "$VENV"
        "$PY" -m pip install --quiet virtualenv
        "$PY" -m virtualenv "$VENV"
    fi
fi
VENV="$(cd "$VENV" && pwd)"
VPY="$VENV/bin/python"
# maturin's build hook runs the `maturin` of the environment.
export PATH="$VENV/bin:$PATH"
"$VPY" -m pip install --quiet --disable-pip-version-check -r python/requirements-test.txt \
    -r python/requirements-ros.txt
# Build and install the package from this checkout (maturin, release).
"$VPY" -m pip install --quiet --disable-pip-version-check --no-build-isolation \
    --force-reinstall --no-deps ./python
t2=$(date +%s)
export UAVTRACK_BIN="$PWD/target/release/uavtrack"
export UAVTRACK_REQUIRE_ROS="${UAVTRACK_REQUIRE_ROS:-1}"
# Run from the tests folder, so that `import uavtrack` is the installed
# package, not the source folder.
(cd python/tests && "$VPY" -m pytest -q -p no:cacheprovider .)
t3=$(date +%s)
echo "== timings: Rust tests $((t1 - t0)) s, Python set-up and build $((t2 - t1)) s, Python tests $((t3 - t2)) s"
