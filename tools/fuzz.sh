#!/usr/bin/env bash
# Fuzzes the problem-file parser and the URDF loader (every target in fuzz/) for a bounded time.
# Usage: tools/fuzz.sh [SECONDS_PER_TARGET]   (default 60)
# Inputs that crash are written by libFuzzer to fuzz/artifacts/<target>/; after fixing the bug,
# copy each into fuzz/regressions/<target>/ so that `cargo test` replays it forever after
# (crates/ctopp-cli/tests/fuzz_regressions.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz
# cargo-fuzz passes -Z sanitizer flags; the stable toolchain accepts them with RUSTC_BOOTSTRAP.
export RUSTC_BOOTSTRAP=1
cd fuzz
for target in $(cargo fuzz list); do
  mkdir -p "corpus/$target"
  case "$target" in
    problem_file) cp ../examples/*.toml "corpus/$target/" ;;
    urdf) cp ../examples/urdf/*.urdf "corpus/$target/" ;;
  esac
  if [ -d "regressions/$target" ]; then cp "regressions/$target"/* "corpus/$target/"; fi
  cargo fuzz run "$target" -- -max_total_time="$seconds" -max_len=8192
done
