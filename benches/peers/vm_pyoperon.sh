#!/usr/bin/env bash
# gpcal's VM against pyoperon's evaluator: the same programs on the same data,
# one thread each, measured side by side in one run. Installs pyoperon into a
# local venv (benches/peers/.venv); nothing here is needed by the tests.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q pyoperon numpy
cargo build --release -q -p gpcal-cli --manifest-path "$root/Cargo.toml"
gpcal="$root/target/release/gpcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# This VM is shared with other tenants: both systems run in alternating rounds
# and each keeps its best pass over every round, so neither is timed alone in a
# busy minute. ROUNDS (default 5) sets how many.
rounds=${ROUNDS:-5}
printf '%-6s %-10s %14s %14s %10s %10s\n' set precision "gpcal GPops/s" "pyoperon" "time ratio" "GPops ratio"
# `operon` is the function set both parsers share (pyoperon has no aq or unary minus).
for set in arith operon; do
  "$gpcal" bench vm --set "$set" --threads 1 --save-programs "$work/p.txt" --save-data "$work/d.csv" --repeats 1 --json > /dev/null
  : > "$work/ours.jsonl"; : > "$work/theirs.jsonl"
  for _ in $(seq "$rounds"); do
    "$gpcal" bench vm --programs "$work/p.txt" --data "$work/d.csv" --threads 1 --precision f32 --repeats 7 --json >> "$work/ours.jsonl"
    "$venv/bin/python" "$here/vm_pyoperon.py" "$work/p.txt" "$work/d.csv" 7 >> "$work/theirs.jsonl"
  done
  "$venv/bin/python" - "$set" "$work/ours.jsonl" "$work/theirs.jsonl" "$work/rows.tsv" <<'PY'
import json, sys
s = sys.argv[1]
best = lambda path: min((json.loads(l) for l in open(path)), key=lambda r: r["seconds"])
ours, theirs = best(sys.argv[2]), best(sys.argv[3])
print(f"{s:<6} {'f32':<10} {ours['gpops']:14.2f} {theirs['gpops']:14.2f} "
      f"{theirs['seconds'] / ours['seconds']:10.2f} {ours['gpops'] / theirs['gpops']:10.2f}")
with open(sys.argv[4], "a") as rows:
    rows.write(f"{s}\tf32\t{ours['gpops']:.2f}\t{theirs['gpops']:.2f}\t{ours['gpops'] / theirs['gpops']:.2f}\n")
PY
done
echo "(time ratio = pyoperon seconds / gpcal seconds on identical programs and rows, best pass of $rounds alternating rounds each; pyoperon evaluates in f32)"
{ printf 'function set\tprecision\tgpcal G node-evaluations/s\tpyoperon\tgpcal / pyoperon\n'; cat "$work/rows.tsv"; } |
  python3 "$root/benches/result.py" vm_pyoperon "The VM against pyoperon's evaluator, one thread" \
    "benches/peers/vm_pyoperon.sh" "The same programs on the same rows, best pass of $rounds alternating rounds each."
python3 "$root/benches/report.py"
