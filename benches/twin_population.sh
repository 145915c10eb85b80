#!/usr/bin/env bash
# The seed paper's method (gp-inverse) and the hybrid on a population of
# twins: TWINS per built-in robot with error kinds and sizes drawn at
# random (twin_population.py), calibrated at gpcal's defaults and scored end
# to end. Installs numpy and this package (maturin) into benches/peers/.venv;
# writes benches/results/twin_population.json and regenerates
# docs/benchmarks.md.
# Usage: benches/twin_population.sh [TWINS] [FIT_POSES] [TEST_POSES]   (default 20 250 400)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
twins=${1:-20}
fit=${2:-250}
test=${3:-400}
venv="$here/peers/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q numpy maturin
(cd "$root/crates/python" && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --release -q)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$venv/bin/python" "$here/twin_population.py" "$twins" "$fit" "$test" > "$work/table.tsv"
python3 "$root/benches/result.py" twin_population \
  "A population of twins: the seed paper's method and the hybrid on arms they were not tuned on" \
  "benches/twin_population.sh $twins $fit $test" \
  "Per built-in robot, $twins twins with geometric errors and, each with probability 0.6, compliance (stiffness spread 3x per joint), gear harmonics (random orders up to 6, random phases), thermal drift and backlash (gravity taking up each loaded joint's play); sizes log-uniform (lengths 0.05-0.5 mm, angles 0.005-0.05 deg, deflection 0.05-0.5 mrad, gear 0.002-0.02 deg, backlash 0.005-0.03 deg), marker up to 200 mm off the flange. $fit fitting poses, $test other marker targets commanded and run on the hidden arm (mean miss, mm). Removed: 1 - gp-inverse's miss / the registered nominal's. Worst decile: the 10 % quantile of removal, the 90 % quantile of hybrid / parametric. Seeds from 7,000,000 (the tests use none of them)." \
  < "$work/table.tsv"
python3 "$root/benches/report.py"
