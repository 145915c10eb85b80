#!/usr/bin/env bash
# What MPI ranks buy on this machine (the `mpi` build, Open MPI): an island
# regression (`regress --distributed islands`) and a data-parallel one
# (`--distributed data`, checked to write the one-process model's bytes) on
# 1 and 2 ranks beside the one-process run on 1 and 2 threads, and a fleet
# of four simulated cells (`calibrate --fleet`) on one rank of 2 threads
# against 2 ranks of 1. The reports give the bytes the ranks sent; the note
# turns them into a communication cost per generation (latency and
# bandwidth of the interconnect as parameters) against the compute per
# generation measured here, and so the rows per rank where more ranks stop
# paying. Writes benches/results/mpi_scaling.json and regenerates
# docs/benchmarks.md.
# Usage: benches/mpi_scaling.sh [ROWS]   (default 100000)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
rows=${1:-100000}
command -v mpirun > /dev/null || {
  echo "mpi_scaling.sh: needs Open MPI (apt-get install libopenmpi-dev openmpi-bin libclang-dev)" >&2
  exit 1
}
venv="$here/peers/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q numpy
cargo build --release -q -p gpcal-cli --features mpi --manifest-path "$root/Cargo.toml" \
  --target-dir "$root/target/mpi"
gpcal="$root/target/mpi/release/gpcal"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

"$venv/bin/python" - "$rows" "$work/data.csv" <<'PY'
import sys
import numpy as np
n, out = int(sys.argv[1]), sys.argv[2]
rng = np.random.default_rng(1)
x = rng.uniform(-3, 3, size=(n, 5)).astype(np.float32)
y = np.sin(x[:, 0]) * np.cos(x[:, 1]) + x[:, 2] * x[:, 3] - 0.5 * x[:, 4] ** 2
with open(out, "w") as f:
    f.write("x0,x1,x2,x3,x4,y\n")
    np.savetxt(f, np.column_stack([x, y]), fmt="%.7g", delimiter=",")
PY
generations=20
settings="--target y --population 500 --generations $generations --max-length 50 --functions add,sub,mul,div,sin,cos --local-search-iterations 0 --precision f32 --seed 1 --quiet"
# One regression: prints its row of the table, tab-separated. Mode `one`
# is the plain run; `islands` and `data` the distributed ones.
regress() {
  local label=$1 mode=$2 ranks=$3 threads=$4
  shift 4
  local run=("$gpcal" --threads "$threads" regress --data "$work/data.csv" --report "$work/r.json"
    --output "$work/model-$mode-$ranks.json")
  if [ "$mode" = one ]; then
    # shellcheck disable=SC2086
    "${run[@]}" $settings > /dev/null
  else
    # shellcheck disable=SC2086
    mpirun --oversubscribe -n "$ranks" "${run[@]}" $settings --distributed "$mode" "$@" > /dev/null
  fi
  python3 - "$label" "$ranks" "$threads" "$work/r.json" <<'PY'
import json, sys
label, ranks, threads, path = sys.argv[1:5]
r = json.load(open(path))
islands = r.get("islands") or {}
traffic = (r.get("data_parallel") or {}).get("traffic") or {}
sent = islands.get("bytes_sent", traffic.get("sum_bytes", 0) + traffic.get("gather_bytes", 0)
                   + traffic.get("exchange_bytes", 0))
messages = islands.get("migrations", traffic.get("sums", 0))
print("\t".join([label, ranks, threads, f"{r['fit_s']:.2f}", f"{r['evaluations']:,}",
                 f"{r['gpops']:.2f}", f"{r['r2_train']:.4f}", str(sent), str(messages)]))
PY
}
{
  echo -e "run\tranks\tthreads per rank\tfit s\tevaluations\tGPops/s\tR2 train\tbytes sent per rank\tmigrations or sums"
  regress "one process" one 1 1
  regress "one process" one 1 2
  regress "islands" islands 1 1 --migration-interval 5 --migrants 5
  regress "islands" islands 2 1 --migration-interval 5 --migrants 5
  regress "data-parallel" data 1 1
  cp "$work/r.json" "$work/data-1.json"
  regress "data-parallel" data 2 1
  cp "$work/r.json" "$work/data-2.json"
} > "$work/islands.tsv"
for ranks in 1 2; do
  cmp -s "$work/model-one-1.json" "$work/model-data-$ranks.json" || {
    echo "mpi_scaling.sh: the data-parallel model on $ranks rank(s) differs from the one-process model" >&2
    exit 1
  }
done

# A fleet of four simulated cells, each a small calibration.
for i in 1 2 3 4; do
  robot=puma560
  [ $((i % 2)) -eq 0 ] && robot=irb140
  "$gpcal" simulate --robot "$robot" --poses 200 --seed "$i" --errors geometric,compliance,gear \
    -o "$work/cell$i.csv" --quiet
  printf '[[cell]]\nname = "c%s"\nrobot = "%s"\ndata = "cell%s.csv"\nseed = %s\noutput = "OUT-%s.json"\n' \
    "$i" "$robot" "$i" "$i" "$i" >> "$work/cells.toml"
done
printf '[defaults]\nmethod = "parametric,gp-inverse"\npopulation = 200\ngenerations = 10\n' > "$work/fleet.toml"
# One fleet run: prints its row, tab-separated.
fleet() {
  local ranks=$1 threads=$2 name="fleet-$1"
  sed "s/OUT/$name/" "$work/cells.toml" >> "$work/$name.toml"
  cat "$work/fleet.toml" "$work/$name.toml" > "$work/$name-all.toml"
  local started ended
  started=$(date +%s.%N)
  if [ "$ranks" = 1 ]; then
    "$gpcal" --threads "$threads" calibrate --fleet "$work/$name-all.toml" --quiet > /dev/null
  else
    mpirun --oversubscribe -n "$ranks" "$gpcal" --threads "$threads" calibrate --fleet "$work/$name-all.toml" \
      --quiet > /dev/null
  fi
  ended=$(date +%s.%N)
  echo -e "fleet of 4 cells\t$ranks\t$threads\t$(python3 -c "print(f'{$ended - $started:.2f}')")\t\t\t\t\t"
}
{
  fleet 1 2
  fleet 2 1
} >> "$work/islands.tsv"
for i in 1 2 3 4; do
  cmp -s "$work/fleet-1-$i.json" "$work/fleet-2-$i.json" || {
    echo "mpi_scaling.sh: cell $i's model differs between 1 and 2 ranks" >&2
    exit 1
  }
done

python3 - "$work/islands.tsv" "$generations" "$rows" "$work/data-1.json" "$work/data-2.json" "$work/note.txt" <<'PY'
import json, math, sys
lines = [l.split("\t") for l in open(sys.argv[1]).read().split("\n")[1:] if l]
generations, rows = int(sys.argv[2]), int(sys.argv[3])
data1, data2 = (json.load(open(p)) for p in sys.argv[4:6])
two = next(l for l in lines if l[0] == "islands" and l[1] == "2")
fit_s, sent, migrations = float(two[3]), int(two[7]), int(two[8])
compute = fit_s / generations
latency, bandwidth = 5e-6, 1e9  # a commodity cluster's interconnect: 5 us, 1 GB/s
# Islands: per migration one length and one message of programs to the next
# rank (both at once, so a rank's cost does not grow with the rank count);
# every generation one all-reduce of one byte (the stop vote), log2(P)
# latencies deep.
per_migration = sent / max(migrations, 1)
def islands_comm(ranks):
    return (2 * latency + per_migration / bandwidth) * migrations / generations + latency * math.ceil(math.log2(max(ranks, 2)))
# Data-parallel: every generation its sums (all-reduces of exact sums, a
# tree: 2 log2(P) latencies, each rank's bytes in and out twice); the
# reading's gathers and exchanges happen once.
traffic = data2["data_parallel"]["traffic"]
sums_per_gen = traffic["sums"] / generations
bytes_per_sum = traffic["sum_bytes"] / max(traffic["sums"], 1)
def data_comm(ranks):
    return sums_per_gen * (2 * latency * math.ceil(math.log2(max(ranks, 2))) + 2 * bytes_per_sum / bandwidth)
# Compute per generation per row, from the one-rank data-parallel run.
per_row = data1["fit_s"] / generations / rows
def rows_that_pay(ranks):
    # Rows per rank at which communication is a tenth of the compute.
    return 10 * data_comm(ranks) / per_row
note = (f"sin(x0)cos(x1) + x2 x3 - 0.5 x4^2, f32, {rows:,} rows, population 500 per island, "
        f"{generations} generations, no local search; islands trade 5 programs every 5 generations. "
        "Islands multiply the programs searched per generation by the rank count at the same wall time "
        "per generation (2 ranks of 1 thread against one process of 1 thread); the data-parallel run "
        "writes the one-process model's bytes on 1 and 2 ranks and splits each generation's rows between "
        "them; the fleet's models are the same bytes on 1 and 2 ranks. "
        "Communication per generation (a model, 5 us latency and 1 GB/s): islands "
        f"{per_migration:.0f} bytes per migration, about {islands_comm(2) * 1e6:.0f} us per generation on 2 "
        f"ranks and {islands_comm(1024) * 1e6:.0f} us on 1024, against {compute * 1e3:.0f} ms of compute per "
        "generation here. Data-parallel: "
        f"{sums_per_gen:.0f} sums of {bytes_per_sum:.0f} bytes per generation, about "
        f"{data_comm(2) * 1e6:.0f} us per generation on 2 ranks and {data_comm(64) * 1e6:.0f} us on 64, against "
        f"{per_row * 1e9:.0f} ns of compute per row per generation: ranks pay while each holds more than "
        f"about {rows_that_pay(2):,.0f} rows (2 ranks) to {rows_that_pay(64):,.0f} rows (64 ranks), "
        "where the communication is a tenth of the compute.")
open(sys.argv[6], "w").write(note)
PY
python3 "$here/result.py" mpi_scaling "MPI ranks: island and data-parallel regression, fleet calibration" \
  "benches/mpi_scaling.sh $rows" "$(cat "$work/note.txt")" < "$work/islands.tsv"
python3 "$here/report.py"
