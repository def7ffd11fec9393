#!/bin/bash
# Converged optimum T*: plain solves (ctopp solve --plain) at growing N of the four problems of
# issue 9, with both solvers. Prints one line per solve; crates/ctopp/tests/fixtures/tstar.json
# was made from its output.   tools/tstar.sh [path/to/ctopp]   (default: target/release/ctopp)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
B=${1:-$ROOT/target/release/ctopp}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
"$B" example > "$W/demo.toml"
sed 's/^torque = \[8.0, 4.0, 1.0, 15.0\].*/torque = [8.0, 4.0, 1.0, 15.0]\nvelocity = [6.0, 6.0, 10.0, 0.6]\nacceleration = [40.0, 80.0, 150.0, 20.0]/' "$W/demo.toml" > "$W/scara_va.toml"
sed "s#urdf = \"urdf/panda.urdf\"#urdf = \"$ROOT/examples/urdf/panda.urdf\"#" "$ROOT/examples/panda_waypoints.toml" > "$W/panda.toml"
sed 's/^# knots = .*/knots = [0.0, 0.25, 0.5, 0.75, 1.0]/' "$W/panda.toml" > "$W/panda_knots.toml"
for f in demo scara_va panda panda_knots; do
  for n in 1001 4001 16001 32001 64001 128001; do
    for solver in reachability socp; do
      [ $solver = socp ] && [ $n -gt 64001 ] && continue
      sed -e "s/^points = .*/points = $n/" -e "s/^name = .*/name = \"$solver\"/" "$W/$f.toml" > "$W/t.toml"
      grep -q '^\[solver\]' "$W/t.toml" || printf '\n[solver]\nname = "%s"\n' $solver >> "$W/t.toml"
      if ! "$B" solve --plain --no-plots --out "$W/out" "$W/t.toml" > "$W/log" 2>&1; then
        echo "$f $n $solver FAILED $(tail -1 "$W/log")"; continue
      fi
      python3 -c "
import json; s=json.load(open('$W/out/summary.json'))
c=s['certificate'] or {}
r=max(s['max_torque_ratio']+(s['max_velocity_ratio'] or [])+(s['max_acceleration_ratio'] or []))
print('$f', s['grid_points'], s['solver'], '%.7f'%s['duration'], 'lb %.7f'%c.get('dual_objective',float('nan')), 'gap %.1e'%c.get('relative_gap',float('nan')), 'ratio %.4f'%r)"
    done
  done
done
