#!/usr/bin/env bash
# How much of the interpreter's speed a whole GP run keeps: `gpcal bench run`
# times a regression run, replays it recording every evaluated program, and
# times the interpreter alone on those programs over the same rows. Koza-1
# (10,000 training rows) and sin-cos (100,000) with regress_peers.py's
# population, generations and limits, no local search; f32 on one and two
# threads, f64 on one. Writes benches/results/engine_share.json and
# regenerates docs/benchmarks.md.
# Usage: benches/engine_share.sh
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
venv="$here/peers/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q numpy
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
gpcal="$root/target/release/gpcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The same data as benches/peers/regress_peers.py.
"$venv/bin/python" - "$work" <<'PY'
import sys
import numpy as np
rng = np.random.default_rng(1)
x = rng.uniform(-1, 1, (20000, 1))
y = x[:, 0] ** 4 + x[:, 0] ** 3 + x[:, 0] ** 2 + x[:, 0]
np.savetxt(f"{sys.argv[1]}/koza1.csv", np.column_stack([x, y]), delimiter=",", header="x0,y", comments="", fmt="%.17g")
x = rng.uniform(-3, 3, (200000, 5))
y = np.sin(x[:, 0]) * np.cos(x[:, 1]) + x[:, 2] * x[:, 3] - 0.5 * x[:, 4] ** 2
np.savetxt(f"{sys.argv[1]}/sincos5.csv", np.column_stack([x, y]), delimiter=",",
           header="x0,x1,x2,x3,x4,y", comments="", fmt="%.17g")
PY
settings="--population 1000 --generations 20 --max-length 50 --max-depth 10 --tournament 5 --functions add,sub,mul,div,sin,cos --local-search-iterations 0 --seed 1"
{
  printf 'problem\tprecision\tthreads\trun GPops/s\tinterpreter GPops/s\tshare\n'
  for problem in koza1:10000 sincos5:100000; do
    name=${problem%%:*}
    rows=${problem##*:}
    for case in f32:1 f32:2 f64:1; do
      precision=${case%%:*}
      threads=${case##*:}
      # shellcheck disable=SC2086
      "$gpcal" bench run --data "$work/$name.csv" --target y --train-rows "0:$rows" $settings \
        --precision "$precision" --threads "$threads" --repeats 3 --json |
        python3 -c "import json, sys; r = json.load(sys.stdin); print(f\"$name\t$precision\t$threads\t{r['run_gpops']:.2f}\t{r['vm_gpops']:.2f}\t{100 * r['share']:.0f} %\")"
    done
  done
} > "$work/table.tsv"
python3 "$here/result.py" engine_share \
  "Whole runs against the interpreter on the same programs" \
  "benches/engine_share.sh" \
  "gpcal bench run: the fastest of three whole runs (regress_peers.py's settings, no local search) against the fastest of three interpreter passes over every program the run evaluated, same rows; share = run throughput / interpreter throughput. What the run spends beyond the interpreter: selection, variation, fitness sums, pole checks, bookkeeping." \
  < "$work/table.tsv"
python3 "$here/report.py"
