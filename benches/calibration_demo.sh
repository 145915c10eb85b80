#!/usr/bin/env bash
# The main job on the demo data (every method on the simulated Puma 560 with
# all four error kinds, compensation judged on the twin), as a benchmark
# result: accuracy and fit time per method. Then regenerate docs/benchmarks.md.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
command="gpcal calibrate --robot puma560 --data data/puma560-measurements.csv --truth data/puma560-truth.toml"
(cd "$root" && target/release/gpcal calibrate --robot puma560 --data data/puma560-measurements.csv \
  --truth data/puma560-truth.toml --quiet --report "$work/report.json" > /dev/null)
python3 - "$work/report.json" <<'PY' | python3 "$here/result.py" calibration_demo \
  "Calibration of the demo twin (Puma 560, all error kinds)" "$command" \
  "Millimetres on the 90 held-out poses; compensation: the twin run at each method's commands; fit time on this machine's cores."
import json, sys
r = json.load(open(sys.argv[1]))
print("\t".join(["method", "validation mean", "validation RMS", "compensation RMS", "fit s"]))
for m in r["methods"]:
    c = m["compensation_mm"]
    print("\t".join([m["method"], f"{m['val_mean_mm']:.4f}", f"{m['val_rms_mm']:.4f}", f"{c['rms']:.4f}", f"{m['fit_s']:.1f}"]))
PY
python3 "$here/report.py"
