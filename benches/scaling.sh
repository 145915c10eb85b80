#!/usr/bin/env bash
# How a whole GP run's time grows with rows and with population: `gpcal
# regress` on sin-cos over five inputs (benches/engine_share.sh's problem),
# f32, every core, no local search, 10 generations; rows 1k to 10M at
# population 500, then population 250 to 4000 at 100k rows. The fit's own
# time (the report's fit_s, without reading the CSV) and its node
# throughput; the slope is fitted over the rows beyond the cache. Peak memory
# against the columns shows what a row costs beyond its data. Writes
# benches/results/scaling.json and regenerates docs/benchmarks.md.
# Usage: benches/scaling.sh [MAX_ROWS]   (default 10000000)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
max_rows=${1:-10000000}
venv="$here/peers/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q numpy
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
gpcal="$root/target/release/gpcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$venv/bin/python" - "$max_rows" "$work/all.csv" <<'PY'
import sys
import numpy as np
n, out = int(sys.argv[1]), sys.argv[2]
rng = np.random.default_rng(1)
with open(out, "w") as f:
    f.write("x0,x1,x2,x3,x4,y\n")
    for start in range(0, n, 500_000):
        m = min(500_000, n - start)
        x = rng.uniform(-3, 3, size=(m, 5)).astype(np.float32)
        y = np.sin(x[:, 0]) * np.cos(x[:, 1]) + x[:, 2] * x[:, 3] - 0.5 * x[:, 4] ** 2
        np.savetxt(f, np.column_stack([x, y]), fmt="%.7g", delimiter=",")
PY
settings="--generations 10 --max-length 50 --max-depth 10 --tournament 5 --functions add,sub,mul,div,sin,cos --local-search-iterations 0 --precision f32 --seed 1 --quiet"
# One run: prints rows, population and the report's figures, tab-separated.
measure() {
  local table=$1 rows=$2 population=$3
  head -n $((rows + 1)) "$work/all.csv" > "$work/data.csv"
  # shellcheck disable=SC2086
  "$gpcal" regress --data "$work/data.csv" --target y --population "$population" $settings \
    --report "$work/report.json" > /dev/null
  python3 - "$table" "$rows" "$population" "$work/report.json" <<'PY'
import json, sys
table, rows, population, path = sys.argv[1:5]
r = json.load(open(path))
print("\t".join([table, rows, population, f"{r['fit_s']:.3f}", f"{r['node_evals']}", f"{r['gpops']:.2f}",
                 f"{r['peak_memory_bytes']}", f"{r['column_bytes']}", f"{r['threads']}"]))
PY
}
{
  for rows in 1000 10000 100000 1000000 10000000; do
    if [ "$rows" -le "$max_rows" ]; then measure rows "$rows" 500; fi
  done
  for population in 250 500 1000 2000 4000; do
    if [ 100000 -le "$max_rows" ]; then measure population 100000 "$population"; fi
  done
} > "$work/raw.tsv"

python3 - "$work/raw.tsv" "$work/table.tsv" "$work/note.txt" <<'PY'
import math, sys
raw = [l.split("\t") for l in open(sys.argv[1]).read().split("\n") if l]
runs = [dict(table=r[0], rows=int(r[1]), population=int(r[2]), fit=float(r[3]), nodes=int(r[4]),
             gpops=float(r[5]), peak=int(r[6]), columns=int(r[7]), threads=r[8]) for r in raw]
with open(sys.argv[2], "w") as out:
    out.write("table\trows\tpopulation\tfit s\tnode evals (G)\tGPops/s\tpeak MB\tcolumns MB\tpeak / columns\n")
    for r in runs:
        out.write(f"{r['table']}\t{r['rows']:,}\t{r['population']}\t{r['fit']:.2f}\t{r['nodes'] / 1e9:.1f}\t{r['gpops']:.1f}\t"
                  f"{r['peak'] / 1e6:.0f}\t{r['columns'] / 1e6:.1f}\t{r['peak'] / r['columns']:.2f}\n")
# Time per node evaluation against rows: slope of log(fit s / node evals) on log(rows)
# (0: linear in the work; the programs differ between data sizes, so the work
# is what is held fixed), and of fit s on rows itself, both from 100k rows up.
big = [r for r in runs if r["table"] == "rows" and r["rows"] >= 100_000]
def slope(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
note = ("sin(x0)cos(x1) + x2 x3 - 0.5 x4^2, f32, no local search, 10 generations, "
        f"{runs[0]['threads']} threads; fit s is the evolution alone (the report's fit_s), without reading the CSV. ")
if len(big) >= 2:
    lx = [math.log(r["rows"]) for r in big]
    time_slope = slope(lx, [math.log(r["fit"]) for r in big])
    per_node = slope(lx, [math.log(r["fit"] / r["nodes"]) for r in big])
    note += (f"From 100k rows up, fit time grows as rows^{time_slope:.2f} and time per node evaluation as "
             f"rows^{per_node:+.2f} (0 is linear: no cliff past the cache). ")
note += "Peak is the process's resident high-water mark, columns the data in f32."
open(sys.argv[3], "w").write(note)
PY
python3 "$here/result.py" scaling "Whole-run time against rows and population" \
  "benches/scaling.sh $max_rows" "$(cat "$work/note.txt")" < "$work/table.tsv"
python3 "$here/report.py"
