#!/usr/bin/env bash
# gpcal's calibrations (nominal, parametric, gp-inverse, hybrid) against a
# plain DH least-squares fit and a black box (extra-trees on the DH fit's
# residuals) on the real UR10 series A (grid, a seeded subset) and D (ISO
# cubes), 50/50 splits, and across series (fitted on one, registered anew on
# half of the other's poses, scored on the rest). Installs numpy, scipy, scikit-learn and this
# package (maturin) into benches/peers/.venv; writes
# benches/results/ur10_baselines.json and regenerates docs/benchmarks.md.
# Usage: benches/peers/ur10_baselines.sh [IPA_FOLDER] [A_SUBSET] [SEEDS]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
data=${1:-$root/../shared/data/ipa-ur10}
subset=${2:-2000}
seeds=${3:-3}
for f in Series_A/measurements_grid.csv Series_D/measurements_iso_cubes.csv; do
  [ -f "$data/$f" ] || { echo "ur10_baselines.sh: no $f under $data" >&2; exit 1; }
done
venv="$here/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q numpy scipy scikit-learn maturin
(cd "$root/crates/python" && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --release -q)
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
gpcal="$root/target/release/gpcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$gpcal" import ipa "$data/Series_A/measurements_grid.csv" -o "$work/a.csv" --quiet
"$gpcal" import ipa "$data/Series_D/measurements_iso_cubes.csv" -o "$work/d.csv" --quiet
"$venv/bin/python" "$here/ur10_baselines.py" "$work/a.csv" "$work/d.csv" "$subset" "$seeds" > "$work/table.tsv"
python3 "$root/benches/result.py" ur10_baselines \
  "Real UR10: gpcal against plain DH least squares and a black box (extra-trees)" \
  "benches/peers/ur10_baselines.sh DATA $subset $seeds" \
  "Millimetres: mean position error on the validation half of each 50/50 split (seeded). Series A: a seeded subset of $subset of its 11,910 grid poses; D: all 632 ISO-cube poses. dh-lsq: 24 DH parameters, base frame and marker by SciPy's Levenberg-Marquardt; extra-trees: scikit-learn's regressor (300 trees, leaves of 2) on the DH fit's residuals from q, sin q, cos q. Across series: fitted on one series' fitting half, every model registered anew (base frame and marker; DH parameters or calibration kept; extra-trees residuals carried through the robot's frame) on the other's first half and scored on its second. gpcal at its defaults (random_state 1)." \
  < "$work/table.tsv"
python3 "$root/benches/report.py"
