#!/usr/bin/env bash
# Creates the peers' Python venv (toppra, cvxpy, Clarabel, Pinocchio, …) at the versions that made
# the committed fixtures. Developer tool only: CI never needs it.
#   tools/peers/setup.sh [VENV]        (default: $PEERS_VENV, else ../peers-venv beside the repo)
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV=${1:-${PEERS_VENV:-$(cd .. && pwd)/peers-venv}}
python3 -m venv "$VENV"
"$VENV/bin/pip" install -q -r tools/peers/requirements.txt
echo "peers venv ready: $VENV   (export PEERS_VENV=$VENV for compare.sh)"
