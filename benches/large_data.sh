#!/usr/bin/env bash
# gpcal regress on a large CSV: wall time and peak memory against the column
# data (issue 3's 10 million rows x 10 columns). Generates the file with numpy
# in the peers' venv; nothing here is needed by the tests. Writes
# benches/results/large_data.json and regenerates docs/benchmarks.md.
# Usage: benches/large_data.sh [ROWS]   (default 10000000)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
rows=${1:-10000000}
venv="$here/peers/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q numpy
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
gpcal="$root/target/release/gpcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$venv/bin/python" - "$rows" "$work/big.csv" <<'PY'
import sys
import numpy as np
n, out = int(sys.argv[1]), sys.argv[2]
rng = np.random.default_rng(1)
with open(out, "w") as f:
    f.write(",".join([f"x{i}" for i in range(9)] + ["y"]) + "\n")
    for start in range(0, n, 500_000):
        m = min(500_000, n - start)
        x = rng.uniform(-3, 3, size=(m, 9)).astype(np.float32)
        y = np.sin(x[:, 0]) * np.cos(x[:, 1]) + x[:, 2] * x[:, 3] - 0.5 * x[:, 4] ** 2
        np.savetxt(f, np.column_stack([x, y]), fmt="%.7g", delimiter=",")
PY
megabytes=$(du -m "$work/big.csv" | cut -f1)
echo "$megabytes MB of CSV, $rows rows" >&2
printf 'run\twall s\tpeak MB\tcolumns MB\tpeak / columns\ttest R^2\n' > "$work/table.tsv"
run() {
  local label=$1
  shift
  "$gpcal" regress --data "$work/big.csv" --target y --holdout 0.25 --quiet \
    --report "$work/r.json" "$@" > /dev/null
  "$venv/bin/python" - "$label" "$work/r.json" >> "$work/table.tsv" <<'PY'
import json, sys
r = json.load(open(sys.argv[2]))
peak, cols = r["peak_memory_bytes"], r["column_bytes"]
print("\t".join([sys.argv[1], f"{r['wall_s']:.1f}", f"{peak / 1e6:.0f}", f"{cols / 1e6:.0f}",
                 f"{peak / cols:.2f}", f"{r['r2_test']:.4f}"]))
PY
}
run "f32, pop 100, 5 generations" --precision f32 --population 100 --generations 5
run "f64, pop 100, 5 generations" --precision f64 --population 100 --generations 5
run "f32, pop 1000, 20 gens, sample 100k" --precision f32 --population 1000 --generations 20 --sample-rows 100000
python3 "$here/result.py" large_data "gpcal regress on a large CSV ($rows rows x 10 columns, $megabytes MB)" \
  "benches/large_data.sh $rows" \
  "sin(x0)cos(x1) + x2 x3 - 0.5 x4^2 over nine inputs, a quarter held out; wall time includes reading the CSV; peak is the process's resident high-water mark, columns the fit's data in its precision." \
  < "$work/table.tsv"
python3 "$here/report.py"
