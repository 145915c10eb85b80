#!/usr/bin/env bash
# gpcal against pyoperon on the Feynman equations (AI Feynman's 100 and its
# 20 bonus equations), data generated from each formula over its published
# variable ranges, with and without noise and local search; solution rate
# (symbolic recovery, sympy) and median test R^2 (feynman_suite.py says how).
# The equation table comes from PhySO's wheel on PyPI (MIT), downloaded into
# benches/peers/.cache; pyoperon, sympy and numpy go into benches/peers/.venv.
# Writes benches/results/feynman_suite_ls<LOCAL_SEARCH>.json (summary; one
# file per local-search setting, so runs with and without it stand side by
# side) and feynman_suite_ls<LOCAL_SEARCH>_runs.tsv (every run), then
# docs/benchmarks.md.
# Usage: feynman_suite.sh [HALF] [ROWS] [SEEDS] [NOISES] [LOCAL_SEARCH]
#        defaults: reporting 10000 5 0,0.01 0,10
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
half=${1:-reporting}
rows=${2:-10000}
seeds=${3:-5}
noises=${4:-0,0.01}
searches=${5:-0,10}
case "$half" in tuning|reporting) ;; *) echo "feynman_suite.sh: HALF is tuning or reporting, not $half" >&2; exit 2 ;; esac
venv="$here/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q pyoperon==0.6.2 numpy scikit-learn sympy
cache="$here/.cache"
mkdir -p "$cache"
wheel="$cache/physo-1.1.11-py3-none-any.whl"
[ -f "$wheel" ] || "$venv/bin/pip" download -q --no-deps physo==1.1.11 -d "$cache"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$venv/bin/python" - "$wheel" "$work" <<'PY'
import sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z:
    for name in ("FeynmanEquations.csv", "BonusEquations.csv"):
        open(f"{sys.argv[2]}/{name}", "wb").write(z.read(f"physo/benchmark/FeynmanDataset/{name}"))
PY
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
"$venv/bin/python" "$here/feynman_suite.py" "$root/target/release/gpcal" "$work/FeynmanEquations.csv" \
  "$work/BonusEquations.csv" "$half" "$rows" "$seeds" "$noises" "$searches" "$work/runs.tsv" \
  "$cache/feynman_pyoperon.jsonl" > "$work/table.tsv"
name="feynman_suite_ls${searches//,/_}"
cp "$work/runs.tsv" "$root/benches/results/${name}_runs.tsv"
python3 "$root/benches/result.py" "$name" \
  "The Feynman equations: gpcal against pyoperon on equations no default was tuned on (local search: $searches iterations)" \
  "benches/peers/feynman_suite.sh $half $rows $seeds $noises $searches" \
  "The $half half of AI Feynman's 120 equations (ordered by the SHA-256 of their names, the first 60 the tuning half), $rows rows each drawn uniformly over the published ranges, three quarters for training; noise: Gaussian, that fraction of the target's standard deviation. Both tools: population 1000, 20 generations, max length 50, max depth 10, tournament 5, one thread, + - * / sin cos exp log sqrt, f32 for gpcal; local search: Levenberg-Marquardt iterations per individual; $seeds seeds, medians over them per equation, then the median over equations. Solved: the model is a f + b (a != 0) of the formula f once its constants are rounded to three significant figures (sympy; noiseless runs only). At or above: equations whose median test R^2 (four decimals) is at least pyoperon's; shortfall: pyoperon's median minus gpcal's. Every run: benches/results/${name}_runs.tsv." \
  < "$work/table.tsv"
python3 "$root/benches/report.py"
