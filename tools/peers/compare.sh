#!/usr/bin/env bash
# ctopp and toppra timed in one run on the same machine, for the README's ratios.
#   tools/peers/compare.sh [sizes...]     (default 101 1001 10001)
set -u
cd "$(dirname "$0")/../.."
SIZES=("${@:-101 1001 10001}")
SIZES=(${SIZES[*]})
PY=${PY:-/work/peers-venv/bin/python}
echo "== ctopp =="
if grep -q "Bench" crates/ctopp-cli/src/main.rs 2>/dev/null; then
    cargo run --release -q -p ctopp-cli -- bench --sizes "$(IFS=,; echo "${SIZES[*]}")" --repeats 9
else
    echo "(ctopp-cli has no bench subcommand here; using the library example)"
    cargo run --release -q -p ctopp --example bench -- "${SIZES[@]}"
fi
echo "== toppra =="
if [ -x "$PY" ]; then
    "$PY" tools/peers/toppra_bench.py --repeats 9 "${SIZES[@]}"
else
    echo "(no python venv at $PY; see tools/peers/README.md)"
fi
