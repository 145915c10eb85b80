#!/usr/bin/env bash
# How long a user waits for a calibration on small data (issue 30): every
# method on 1,000 fitting poses of a simulated Puma 560 with geometric,
# compliance and gear errors (1,430 poses, 30 % held out), on this machine's
# cores; fit time and compensation per method, and the whole command's wall
# time. The demo job's times are in calibration_demo (benches/calibration_demo.sh).
# Writes benches/results/calibration_speed.json and regenerates docs/benchmarks.md.
# Usage: benches/calibration_speed.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
gpcal="$root/target/release/gpcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$gpcal" simulate --robot puma560 --errors geometric,compliance,gear --poses 1430 --seed 7 \
  --output "$work/poses.csv" --save-truth "$work/truth.toml" --quiet
start=$(date +%s.%N)
"$gpcal" calibrate --robot puma560 --data "$work/poses.csv" --truth "$work/truth.toml" \
  --method all --quiet --report "$work/report.json" > /dev/null
end=$(date +%s.%N)
python3 - "$work/report.json" "$start" "$end" <<'PY' > "$work/table.tsv"
import json, sys
r = json.load(open(sys.argv[1]))
wall = float(sys.argv[3]) - float(sys.argv[2])
print("\t".join(["method", "compensation RMS (mm)", "fit s"]))
for m in r["methods"]:
    print("\t".join([m["method"], f"{m['compensation_mm']['rms']:.4f}", f"{m['fit_s']:.1f}"]))
print("\t".join(["whole command", "", f"{wall:.1f}"]))
PY
python3 "$here/result.py" calibration_speed \
  "Calibration time on 1,000 poses (simulated Puma 560)" \
  "gpcal simulate --robot puma560 --errors geometric,compliance,gear --poses 1430 --seed 7; gpcal calibrate --method all" \
  "1,001 fitting poses, 429 held out; compensation: the twin run at each method's commands on the held-out poses; fit time on this machine's cores (targets of issue 30: all methods within 60 s, the hybrid within 15 s)." \
  < "$work/table.tsv"
python3 "$here/report.py"
