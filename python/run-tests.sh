#!/usr/bin/env bash
# Builds the ctopp Python package into a virtual environment and runs its pytest suite.
#
#   python/run-tests.sh [pytest args]
#
# Needs Python >= 3.10 with venv and pip, and Rust; maturin, numpy, pytest and dask come from
# PyPI. The venv is kept in the Cargo target folder (CTOPP_PY_VENV overrides it), so a second
# run only rebuilds the extension. CTOPP_PY_NO_DASK=1 skips installing dask (its tests skip).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(dirname "$here")"
target="${CARGO_TARGET_DIR:-$root/target}"
venv="${CTOPP_PY_VENV:-$target/python-venv}"
python="${PYTHON:-python3}"

step() { echo "run-tests.sh: $1 ($SECONDS s so far)" >&2; }
step "virtual environment $venv"
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
py="$venv/bin/python"
# maturin's build backend runs the `maturin` executable from PATH.
export PATH="$venv/bin:$PATH"
extras=()
if [ "${CTOPP_PY_NO_DASK:-0}" != 1 ]; then
  extras+=("dask[distributed]")
fi
step "installing maturin, numpy, pytest${extras:+ and ${extras[*]}}"
"$py" -m pip install --quiet --disable-pip-version-check "maturin>=1.9.4,<2" numpy pytest "${extras[@]}"
step "building and installing the ctopp package"
# The package itself, built in release mode by maturin into the shared Cargo target folder.
"$py" -m pip install --quiet --disable-pip-version-check --no-build-isolation --no-deps \
  --force-reinstall "$here"
step "building the ctopp CLI"
# The CLI, which the suite runs to check that Python and the CLI give the same numbers.
# (A copy: a shared target folder's binary may be rebuilt from another tree meanwhile.)
cargo build --quiet --release -p ctopp-cli --bin ctopp
cp "$target/release/ctopp" "$venv/bin/ctopp-under-test"
export CTOPP_CLI="$venv/bin/ctopp-under-test"

step "running pytest"
# From tests/, so that the source folder ctopp/ (without the compiled extension) does not
# shadow the installed package.
cd "$here/tests"
# (`python -m pytest`: the venv's `pytest` script names the interpreter it was installed with,
# which is another tree's in a copied target folder.)
exec "$py" -m pytest -q -p no:cacheprovider "$@"
