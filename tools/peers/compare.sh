#!/usr/bin/env bash
# ctopp, toppra and copp timed in one run on the same machine, for the README's ratios.
#   tools/peers/compare.sh [sizes...]            (default 101 1001 10001)
#   FIXTURE=crates/ctopp/tests/fixtures/peer_timings.json tools/peers/compare.sh
# Runs `ctopp bench`, tools/peers/toppra_bench.py (venv python) and the copp_compare example
# (ctopp vs the Rust crate copp); REPEATS (default 15) applies to all three; with FIXTURE set, also writes all figures as one JSON file.
set -u
cd "$(dirname "$0")/../.."
SIZES=("${@:-101 1001 10001}")
SIZES=(${SIZES[*]})
CSV=$(IFS=,; echo "${SIZES[*]}")
PEERS_VENV=${PEERS_VENV:-$(cd .. && pwd)/peers-venv}
PY=${PY:-$PEERS_VENV/bin/python}
REPEATS=${REPEATS:-15}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
cargo build --release -q -p ctopp-cli -p ctopp --example copp_compare || exit 1
echo "== ctopp bench =="
cargo run --release -q -p ctopp-cli -- bench --sizes "$CSV" --repeats "$REPEATS" | tee "$OUT/ctopp.txt"
echo "== toppra =="
if [ -x "$PY" ]; then
    "$PY" tools/peers/toppra_bench.py --repeats "$REPEATS" "${SIZES[@]}" | tee "$OUT/toppra.txt"
else
    echo "(no python venv at $PY: run tools/peers/setup.sh, or set PEERS_VENV / PY)"
fi
echo "== ctopp vs copp =="
cargo run --release -q -p ctopp --example copp_compare -- --sizes "$CSV" --repeats "$REPEATS" \
    --json "$OUT/copp.json" | tee "$OUT/copp.txt"
if [ -n "${FIXTURE:-}" ]; then
    python3 - "$OUT" "$FIXTURE" <<'PYEOF'
import json, re, sys, datetime, os, platform
out, fixture = sys.argv[1], sys.argv[2]
def secs(v, unit):
    return float(v) * {"µs": 1e-6, "ms": 1e-3, "s": 1.0}[unit]
ctopp = []
for line in open(os.path.join(out, "ctopp.txt")):
    cells = re.findall(r"([0-9.]+) (µs|ms|s)\b", line)
    m = re.match(r"\s*(\d+)\s", line)
    # the columns of `ctopp bench`'s first table (its second, default vs plain, has fewer)
    names = ["path_eval", "build", "reachability", "ipm_time_energy", "clarabel_time_energy",
             "ipm_time_variation"]
    if m and len(cells) >= len(names):
        ctopp.append({"points": int(m.group(1)),
                      **{f"median_{n}_s": secs(*c) for n, c in zip(names, cells)}})
toppra = []
path = os.path.join(out, "toppra.txt")
if os.path.exists(path):
    for line in open(path):
        m = re.match(r"\s*(\d+)\s+([0-9.]+) ms\s+([0-9.]+)", line)
        if m:
            toppra.append({"points": int(m.group(1)), "median_solve_s": float(m.group(2)) * 1e-3,
                           "duration_spec_formula": float(m.group(3))})
doc = {
    "note": ("Informational timings, no test asserts them. Made by tools/peers/compare.sh "
             f"(FIXTURE=... tools/peers/compare.sh) on {datetime.date.today().isoformat()}, "
             f"{platform.machine()} Linux VM with 2 cores shared with other jobs (load varied), "
             "release build. ctopp_bench: `ctopp bench` medians. toppra: toppra_bench.py "
             "(constraint setup + compute_parameterization, collocation, seidel). copp: "
             "examples/copp_compare.rs (ctopp vs copp 0.2 TOPP2-RA / COPP2-SOCP on the same "
             "samples, dynamics and limits; each duration recomputed from the profile with the "
             "formulation formula; peak torque ratios in both discretizations)."),
    "date": datetime.date.today().isoformat(),
    "machine": {"cores": os.cpu_count(), "arch": platform.machine(), "shared": True},
    "ctopp_bench": ctopp,
    "toppra": toppra,
    "copp_compare": json.load(open(os.path.join(out, "copp.json"))),
}
with open(fixture, "w") as f:
    json.dump(doc, f, indent=1, ensure_ascii=False)
    f.write("\n")
print("wrote", fixture)
PYEOF
fi
