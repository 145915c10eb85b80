#!/usr/bin/env bash
# gpcal.SymbolicRegressor against pyoperon.sklearn.SymbolicRegressor in one
# Python process, on the same arrays and budget (regress_peers.py's
# settings), and the binding's own share of gpcal's fit. Installs pyoperon,
# numpy and this package (maturin) into benches/peers/.venv; writes
# benches/results/python_peers.json and regenerates docs/benchmarks.md.
# Usage: benches/peers/python_peers.sh [THREADS]   (default 1)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
venv="$here/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q pyoperon numpy maturin
(cd "$root/crates/python" && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --release -q)
threads=${1:-1}
"$venv/bin/python" "$here/python_peers.py" "$threads" > "$here/.python_peers.tsv"
python3 "$root/benches/result.py" python_peers \
  "In one Python process: gpcal.SymbolicRegressor against pyoperon's" \
  "benches/peers/python_peers.sh $threads" \
  "Koza-1 (10,000 training rows) and sin-cos (100,000), f32, $threads thread(s), seeds 1-3, regress_peers.py's population, generations and limits; medians. Binding overhead: the share of gpcal's fit spent outside the engine (array checks and conversion)." \
  < "$here/.python_peers.tsv"
rm -f "$here/.python_peers.tsv"
python3 "$root/benches/report.py"
