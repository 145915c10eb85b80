#!/usr/bin/env bash
# Real data: the IPA UR10 laser-tracker Series D (632 poses), five random
# 50/50 splits, default settings; nominal, parametric and hybrid validation
# mean per split and over all five. Writes benches/results/ur10_ipa.json and
# regenerates docs/benchmarks.md. The data stays outside the repository.
# Usage: benches/ur10_ipa.sh [IPA_FOLDER]   (default ../shared/data/ipa-ur10)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
data=${1:-$root/../shared/data/ipa-ur10}
[ -f "$data/Series_D/measurements_iso_cubes.csv" ] || {
  echo "ur10_ipa.sh: no Series D under $data" >&2
  exit 1
}
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
gpcal="$root/target/release/gpcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$gpcal" import ipa "$data/Series_D/measurements_iso_cubes.csv" -o "$work/ur10-d.csv" --quiet
for split in 1 2 3 4 5; do
  "$gpcal" calibrate --robot ur10 --data "$work/ur10-d.csv" --holdout 0.5 --split-seed "$split" \
    --method nominal,parametric,hybrid --quiet --report "$work/split$split.json" > /dev/null
done
command="gpcal import ipa Series_D/measurements_iso_cubes.csv -o ur10-d.csv; gpcal calibrate --robot ur10 --data ur10-d.csv --holdout 0.5 --split-seed S --method nominal,parametric,hybrid (S = 1..5)"
python3 - "$work" <<'PY' | python3 "$here/result.py" ur10_ipa \
  "Real UR10 (IPA Series D, 632 poses, five 50/50 splits)" "$command" \
  "Millimetres: forward position error on each split's 316 held-out poses (their mean); the last row is the mean over the splits. Default settings."
import json, sys
names = ["nominal", "parametric", "hybrid"]
print("\t".join(["split"] + [f"{n} mean" for n in names] + ["hybrid fit s"]))
sums = [0.0] * len(names)
for split in range(1, 6):
    r = json.load(open(f"{sys.argv[1]}/split{split}.json"))
    by = {m["method"]: m for m in r["methods"]}
    means = [by[n]["val_mean_mm"] for n in names]
    sums = [s + m for s, m in zip(sums, means)]
    print("\t".join([str(split)] + [f"{m:.3f}" for m in means] + [f"{by['hybrid']['fit_s']:.0f}"]))
print("\t".join(["mean"] + [f"{s / 5:.3f}" for s in sums] + [""]))
PY
python3 "$here/report.py"
