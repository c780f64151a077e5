#!/usr/bin/env bash
# Side-by-side runs of uavtrack and peer solvers (IPOPT via CasADi, NLopt, SCIP).
#
#   bash bench/peers/run.sh              # full run (about an hour on 2 cores)
#   bash bench/peers/run.sh --quick      # fewer instances, for a quick look
#   bash bench/peers/run.sh --help       # every option (--scip-time-limit S, ...)
#   bash bench/peers/run.sh --setup-only # only create the Python environment
#   bash bench/peers/run.sh --global     # SCIP vs `--solver global` on the continuous
#                                        # problem (scip_global.py; --help for options)
#   bash bench/peers/run.sh --constrained  # IPOPT vs the aware multi-start on the
#                                        # constrained problem of spec §9 v3
#                                        # (constrained.py; --help for options)
#
# Creates bench/peers/.venv from requirements.txt when missing (or when the
# requirements changed), builds uavtrack with `cargo build --release` and
# writes bench/peers/out/peers.md (also printed) and out/peers.json.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
req="$here/requirements.txt"
stamp="$venv/.requirements.sha256"
want="$(sha256sum "$req" | cut -d' ' -f1)"
if [[ ! -x "$venv/bin/python" || ! -f "$stamp" || "$(cat "$stamp")" != "$want" ]]; then
    echo "setting up $venv" >&2
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --upgrade pip
    "$venv/bin/pip" install --quiet -r "$req"
    echo "$want" > "$stamp"
fi
if [[ "${1:-}" == "--setup-only" ]]; then
    exit 0
fi
if [[ "${1:-}" == "--global" ]]; then
    shift
    exec "$venv/bin/python" "$here/scip_global.py" "$@"
fi
if [[ "${1:-}" == "--constrained" ]]; then
    shift
    exec "$venv/bin/python" "$here/constrained.py" "$@"
fi
exec "$venv/bin/python" "$here/peers.py" "$@"
