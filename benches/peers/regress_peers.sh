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
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$venv/bin/python" "$here/regress_peers.py" "$root/target/release/gpcal" "$@" | tee "$work/table.md"
# The printed table as a benchmark result (its header's trailing remark as the note).
python3 - "$work/table.md" <<'PY' > "$work/table.tsv"
import sys
lines = [l.rstrip("\n") for l in open(sys.argv[1]) if l.startswith("|")]
head, _, remark = lines[0].rpartition("|")
cells = lambda l: [c.strip() for c in l.strip().strip("|").split("|")]
print("\t".join(cells(head)))
for l in lines[2:]:
    print("\t".join(cells(l)))
print(remark.strip(), file=open(sys.argv[1] + ".note", "w"))
PY
name=regress_peers
[ "${1:-}" = "--sr-benchmarks" ] && name=regress_peers_sr
settings=$(env | grep '^PEERS_' | sort | tr '\n' ' ' || true)
python3 "$root/benches/result.py" "$name" "Symbolic regression against pyoperon and gplearn" \
  "${settings}benches/peers/regress_peers.sh $*" "$(cat "$work/table.md.note")" < "$work/table.tsv"
python3 "$root/benches/report.py"
