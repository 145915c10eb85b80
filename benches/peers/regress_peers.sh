#!/usr/bin/env bash
# Symbolic regression side by side: gpcal, pyoperon and gplearn on the same
# data with the same budget (population 1000, 20 generations, max length 50,
# max depth 10, tournament 5, functions + - * protected-div sin cos), one table.
# Usage: regress_peers.sh [THREADS...] [-- LM_ITERATIONS]; defaults: 1 2, no LM.
#        regress_peers.sh --sr-benchmarks ../shared/data/sr-benchmarks [SEEDS] [-- LM_ITERATIONS]
# Environment: PEERS_SEEDS=1-10 (medians over seeds), PEERS_TOOLS=gpcal,pyoperon,
# PEERS_PROBLEMS=sincos5-100k, PEERS_SKIP_GPLEARN=1 (see regress_peers.py).
# Installs pyoperon and gplearn into a local venv (benches/peers/.venv);
# nothing here is needed by the tests.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q pyoperon==0.6.2 gplearn==0.4.3 numpy scikit-learn
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
exec "$venv/bin/python" "$here/regress_peers.py" "$root/target/release/gpcal" "$@"
