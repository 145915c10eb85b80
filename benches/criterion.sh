#!/usr/bin/env bash
# The criterion micro-benchmarks (benches/*.rs) as one result: the mean time
# per iteration of each benchmark with its 95 % confidence interval, and the
# throughput where the benchmark declares one. Writes
# benches/results/criterion.json and regenerates docs/benchmarks.md.
# Usage: benches/criterion.sh [BENCH...]   (default: every bench target)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
benches=("$@")
[ ${#benches[@]} -gt 0 ] || benches=(vm_throughput vm_per_op kinematics calibration engine)
# Fresh estimates only: a benchmark not run now must not show an old figure.
rm -rf "$root/target/criterion"
for b in "${benches[@]}"; do
  cargo bench -q --manifest-path "$root/Cargo.toml" -p gpcal-benches --bench "$b" -- --noplot > /dev/null
done
python3 - "$root/target/criterion" <<'PY' | python3 "$here/result.py" criterion \
  "Criterion micro-benchmarks" "benches/criterion.sh ${benches[*]}" \
  "Mean time per iteration with its 95 % confidence interval (criterion's defaults); throughput where the benchmark declares its elements or bytes."
import json, os, sys

def unit(ns):
    for scale, name in ((1e9, "s"), (1e6, "ms"), (1e3, "us")):
        if ns >= scale:
            return ns / scale, name
    return ns, "ns"

rows = []
for folder, _, files in os.walk(sys.argv[1]):
    if os.path.basename(folder) != "new" or "estimates.json" not in files:
        continue
    bench = json.load(open(os.path.join(folder, "benchmark.json")))
    mean = json.load(open(os.path.join(folder, "estimates.json")))["mean"]
    value, name = unit(mean["point_estimate"])
    lo, hi = (mean["confidence_interval"][k] / (mean["point_estimate"] / value) for k in ("lower_bound", "upper_bound"))
    rate = ""
    throughput = bench.get("throughput") or {}
    for kind, label in (("Elements", "elements/s"), ("Bytes", "bytes/s")):
        if kind in throughput:
            per_s = throughput[kind] / (mean["point_estimate"] * 1e-9)
            rate = f"{per_s:.3e} {label}"
    rows.append((bench["full_id"], f"{value:.3f} {name}", f"{lo:.3f} - {hi:.3f} {name}", rate))
print("\t".join(["benchmark", "mean", "95 % interval", "throughput"]))
for r in sorted(rows):
    print("\t".join(c if c else "-" for c in r))
PY
python3 "$here/report.py"
