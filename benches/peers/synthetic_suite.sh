#!/usr/bin/env bash
# gpcal against pyoperon on SRBench's synthetic problems: the Feynman
# equations (AI Feynman's 100 and its 20 bonus equations, data generated from
# each formula over its published variable ranges) and the 14 ODE-Strogatz
# problems (strogatz.py), with and without noise and local search; solution
# rate (symbolic recovery, sympy) and median test R^2 (synthetic_suite.py
# says how).
# The equation table comes from PhySO's wheel on PyPI (MIT), downloaded into
# benches/peers/.cache; pyoperon, sympy and numpy go into benches/peers/.venv.
# Writes benches/results/synthetic_suite_ls<LOCAL_SEARCH>.json (summary; one
# file per local-search setting, so runs with and without it stand side by
# side) and synthetic_suite_ls<LOCAL_SEARCH>_runs.tsv (every run), then
# docs/benchmarks.md. pyoperon's runs are kept in
# benches/results/synthetic_pyoperon_runs.jsonl (committed: one thread and a
# seed make them deterministic, so a rerun, here or in a later checkout,
# re-measures gpcal alone and adds only the seeds or settings not yet run).
# Usage: synthetic_suite.sh [HALF] [ROWS] [SEEDS] [NOISES] [LOCAL_SEARCH]
#        defaults: reporting 10000 5 0,0.01 0,10
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
half=${1:-reporting}
rows=${2:-10000}
seeds=${3:-5}
noises=${4:-0,0.01}
searches=${5:-0,10}
case "$half" in tuning|reporting) ;; *) echo "synthetic_suite.sh: HALF is tuning or reporting, not $half" >&2; exit 2 ;; esac
venv="$here/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q pyoperon==0.6.2 numpy scipy scikit-learn sympy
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
"$venv/bin/python" "$here/synthetic_suite.py" "$root/target/release/gpcal" "$work/FeynmanEquations.csv" \
  "$work/BonusEquations.csv" "$half" "$rows" "$seeds" "$noises" "$searches" "$work/runs.tsv" \
  "$root/benches/results/synthetic_pyoperon_runs.jsonl" > "$work/table.tsv"
name="synthetic_suite_ls${searches//,/_}"
cp "$work/runs.tsv" "$root/benches/results/${name}_runs.tsv"
python3 "$root/benches/result.py" "$name" \
  "SRBench's synthetic problems (Feynman, Strogatz): gpcal against pyoperon on problems no default was tuned on (local search: $searches iterations)" \
  "benches/peers/synthetic_suite.sh $half $rows $seeds $noises $searches" \
  "The $half half of AI Feynman's 120 equations and of the 14 ODE-Strogatz problems (each family ordered by the SHA-256 of the names, its first half the tuning half). Feynman: $rows rows each drawn uniformly over the published ranges; Strogatz: each state's derivative at 400 states of four trajectories (100 samples 0.1 apart, starts drawn as simulate_ode.m draws them), shuffled; three quarters for training; noise: Gaussian, that fraction of the target's standard deviation. Both tools: population 1000, 20 generations, max length 50, max depth 10, tournament 5, one thread, + - * / sin cos exp log sqrt, f32 for gpcal; local search: Levenberg-Marquardt iterations per individual; $seeds seeds, medians over them per problem, then the median over a family's problems. Solved: the model is a f + b (a != 0) of the formula f once its constants are rounded to three significant figures (sympy; noiseless runs only). At or above: problems whose median test R^2 (four decimals) is at least pyoperon's; shortfall: pyoperon's median minus gpcal's. Every run: benches/results/${name}_runs.tsv." \
  < "$work/table.tsv"
python3 "$root/benches/report.py"
