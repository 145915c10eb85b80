"""gpcal, pyoperon and gplearn on the same problems and budget; prints a table.

argv: path to the gpcal binary, then thread counts, optionally `-- N` for N
Levenberg-Marquardt iterations (gpcal and pyoperon; gplearn has none); or
`--sr-benchmarks FOLDER [SEEDS] [-- N]` for the median test R^2 of gpcal and
pyoperon on each benchmark file (train/test rows from the JSON beside it).
Datasets (as issue 3 specifies): Koza-1 x^4+x^3+x^2+x, 10,000 rows, x in
[-1, 1]; sin(x0)cos(x1) + x2 x3 - 0.5 x4^2, 100,000 rows, x in [-3, 3]; each
with as many test rows drawn from the same range. Set PEERS_SKIP_GPLEARN=1 to
leave gplearn out (it is slow on 100,000 rows). gpcal evolves in f32 like pyoperon
(PEERS_GPCAL_PRECISION=f64 to change). PEERS_PROBLEMS=koza1-10k runs one problem.
PEERS_SEEDS=1-10 runs every tool over those seeds (default: seed 1) and adds a
median row per tool: with local search the full formula of the 100,000-row
problem is found by some seeds and not others, for every tool, so one seed
compares luck. PEERS_TOOLS=pyoperon (a comma list of gpcal, pyoperon,
gplearn) runs only those tools; the speed-up column then needs gpcal.
Without local search pyoperon's node throughput is counted too (the lengths
of the programs it evaluated, from a per-generation callback; see
_NodeCountingGP), so both tools' GPops/s come from the same hour.
gpcal reports its most accurate front member (`--select accuracy`), the model
these figures have always scored.
"""

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

# Max depth 10 is pyoperon's default; both tools get it explicitly.
GENERATIONS, POPULATION, MAX_LENGTH, MAX_DEPTH, TOURNAMENT = 20, 1000, 50, 10, 5


def problems():
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (20000, 1))
    yield "koza1-10k", x, x[:, 0] ** 4 + x[:, 0] ** 3 + x[:, 0] ** 2 + x[:, 0], 10000
    x = rng.uniform(-3, 3, (200000, 5))
    y = np.sin(x[:, 0]) * np.cos(x[:, 1]) + x[:, 2] * x[:, 3] - 0.5 * x[:, 4] ** 2
    yield "sincos5-100k", x, y, 100000


def r2(y, p):
    return 1.0 - float(np.sum((y - p) ** 2) / np.sum((y - y.mean()) ** 2))


def gpcal_report(binary, x, y, n_train, threads, lm, seed, work, functions="add,sub,mul,div,sin,cos"):
    """The report of one `gpcal regress` run at this file's budget (rows
    before `n_train` train, the rest test)."""
    path = os.path.join(work, "data.csv")
    names = [f"x{i}" for i in range(x.shape[1])]
    np.savetxt(path, np.column_stack([x, y]), delimiter=",", header=",".join(names + ["y"]), comments="", fmt="%.17g")
    report = os.path.join(work, "report.json")
    args = [binary, "regress", "--data", path, "--target", "y", "--train-rows", f"0:{n_train}",
            "--test-rows", f"{n_train}:{len(y)}", "--population", str(POPULATION), "--generations", str(GENERATIONS),
            "--max-length", str(MAX_LENGTH), "--max-depth", str(MAX_DEPTH), "--tournament", str(TOURNAMENT),
            "--functions", functions,
            "--local-search-iterations", str(lm), "--threads", str(threads), "--seed", str(seed), "--quiet",
            "--select", "accuracy",
            "--precision", os.environ.get("PEERS_GPCAL_PRECISION", "f32"),
            "--report", report]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    with open(report) as f:
        return json.load(f)


def run_gpcal(binary, x, y, n_train, threads, lm, seed, work):
    r = gpcal_report(binary, x, y, n_train, threads, lm, seed, work)
    return r["wall_s"], r["r2_test"], r["gpops"]


class _NodeCountingGP:
    """Operon's GP algorithm with a per-generation callback that sums the
    lengths of the programs it evaluated (generation 0's population, then each
    generation's offspring), so pyoperon gets a node throughput (nodes x rows
    / s) like gpcal's `gpops`. Operon keeps parents and offspring in one
    vector (`Individuals`: the population, then the offspring); the callback's
    own time is taken off the wall time. An offspring Operon did not evaluate
    (its evaluation count runs ~0.1 % short of population x generations) is
    still counted, which favours pyoperon by that much."""

    def __init__(self, op, population, *args):
        self._gp = op.GeneticProgrammingAlgorithm(*args)
        self.population, self.nodes, self.callback_s = population, 0, 0.0

    def Run(self, rng, callback=None, threads=0, warm_start=False):
        def count():
            start = time.perf_counter()
            individuals = self._gp.Individuals
            part = individuals[:self.population] if self._gp.Generation == 0 else individuals[self.population:]
            self.nodes += sum(i.Genotype.Length for i in part)
            self.callback_s += time.perf_counter() - start
        return self._gp.Run(rng, count, threads, warm_start)

    def __getattr__(self, name):
        return getattr(self._gp, name)


def run_pyoperon(x, y, n_train, threads, lm, seed):
    """Wall time, test R^2 and (without local search) node throughput of one pyoperon run."""
    import pyoperon
    import pyoperon.sklearn as sklearn
    from pyoperon.sklearn import SymbolicRegressor
    runs = []

    def counting_gp(*args):
        runs.append(_NodeCountingGP(pyoperon, POPULATION, *args))
        return runs[-1]

    class Operon:  # pyoperon's module, but with the counting algorithm (sklearn.py calls it as `op`)
        def __getattr__(self, name):
            if name == "GeneticProgrammingAlgorithm" and not lm:
                return counting_gp
            return getattr(pyoperon, name)

    model = SymbolicRegressor(allowed_symbols="add,sub,mul,div,sin,cos,constant,variable", population_size=POPULATION,
                              generations=GENERATIONS, max_length=MAX_LENGTH, max_depth=MAX_DEPTH, tournament_size=TOURNAMENT,
                              optimizer_iterations=lm, n_threads=threads, random_state=seed, max_evaluations=10**12)
    sklearn.op = Operon()
    try:
        start = time.perf_counter()
        model.fit(x[:n_train], y[:n_train])
        wall = time.perf_counter() - start
    finally:
        sklearn.op = pyoperon
    score = r2(y[n_train:], model.predict(x[n_train:]))
    if not runs:
        return wall, score, None
    wall -= runs[0].callback_s
    return wall, score, runs[0].nodes * n_train / wall / 1e9


def run_gplearn(x, y, n_train, threads, seed):
    from gplearn.genetic import SymbolicRegressor
    model = SymbolicRegressor(population_size=POPULATION, generations=GENERATIONS, tournament_size=TOURNAMENT,
                              function_set=("add", "sub", "mul", "div", "sin", "cos"), n_jobs=threads,
                              random_state=seed, parsimony_coefficient=0.001)
    start = time.perf_counter()
    model.fit(x[:n_train], y[:n_train])
    wall = time.perf_counter() - start
    return wall, r2(y[n_train:], model.predict(x[n_train:])), None


def selected_tools():
    """PEERS_TOOLS as a list (default: all three)."""
    return os.environ.get("PEERS_TOOLS", "gpcal,pyoperon,gplearn").split(",")


def sr_benchmarks(binary, folder, seeds, lm):
    """Median test R^2 over `seeds` on every benchmark file (train/test rows from
    its JSON), with `lm` Levenberg-Marquardt iterations per individual; a tool
    left out of PEERS_TOOLS gets '-' in its columns (both tools are
    deterministic per seed, so one tool's column can be re-run alone)."""
    import glob
    tools = selected_tools()
    print(f"| benchmark | rows train/test | gpcal median test R^2 | pyoperon median test R^2 | gpcal median wall s | pyoperon median wall s |  ({seeds} seeds, LM iterations {lm})")
    print("|---|---|---:|---:|---:|---:|")
    for meta_path in sorted(glob.glob(os.path.join(folder, "*.json"))):
        with open(meta_path) as f:
            meta = json.load(f)["metadata"]
        csv = os.path.join(folder, meta["filename"])
        with open(csv) as f:
            header = f.readline().strip().split(",")
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
        target = header.index(meta["target"])
        x = np.delete(data, target, axis=1)
        y = data[:, target]
        tr, te = meta["training_rows"], meta["test_rows"]
        train = slice(tr["start"], tr["end"])
        test = slice(te["start"], te["end"])
        ours, theirs = [], []
        with tempfile.TemporaryDirectory() as work:
            report = os.path.join(work, "r.json")
            for seed in range(1, seeds + 1):
                args = [binary, "regress", "--data", csv, "--target", meta["target"],
                        "--train-rows", f"{tr['start']}:{tr['end']}", "--test-rows", f"{te['start']}:{te['end']}",
                        "--population", str(POPULATION), "--generations", str(GENERATIONS),
                        "--max-length", str(MAX_LENGTH), "--max-depth", str(MAX_DEPTH), "--tournament", str(TOURNAMENT),
                        "--functions", "add,sub,mul,div,sin,cos", "--threads", "1", "--seed", str(seed),
                        "--local-search-iterations", str(lm), "--select", "accuracy",
                        "--precision", os.environ.get("PEERS_GPCAL_PRECISION", "f32"), "--quiet", "--report", report]
                if "gpcal" in tools:
                    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
                    with open(report) as f:
                        r = json.load(f)
                    ours.append((r["r2_test"], r["wall_s"]))
                if "pyoperon" not in tools:
                    continue
                from pyoperon.sklearn import SymbolicRegressor
                model = SymbolicRegressor(allowed_symbols="add,sub,mul,div,sin,cos,constant,variable",
                                          population_size=POPULATION, generations=GENERATIONS, max_length=MAX_LENGTH, max_depth=MAX_DEPTH,
                                          tournament_size=TOURNAMENT, optimizer_iterations=lm, n_threads=1,
                                          random_state=seed, max_evaluations=10**12)
                start = time.perf_counter()
                model.fit(x[train], y[train])
                wall = time.perf_counter() - start
                theirs.append((r2(y[test], model.predict(x[test])), wall))
        def med(v, k, digits):
            return f"{float(np.median([e[k] for e in v])):.{digits}f}" if v else "-"
        print(f"| {meta['name']} | {tr['end'] - tr['start']}/{te['end'] - te['start']} | {med(ours, 0, 4)} | "
              f"{med(theirs, 0, 4)} | {med(ours, 1, 2)} | {med(theirs, 1, 2)} |", flush=True)


def main():
    binary = sys.argv[1]
    rest = sys.argv[2:]
    lm = 0
    if "--" in rest:
        i = rest.index("--")
        lm = int(rest[i + 1])
        rest = rest[:i]
    if rest and rest[0] == "--sr-benchmarks":
        sr_benchmarks(binary, rest[1], int(rest[2]) if len(rest) > 2 else 10, lm)
        return
    threads = [int(t) for t in rest] or [1, 2]
    first, _, last = os.environ.get("PEERS_SEEDS", "1").partition("-")
    seeds = list(range(int(first), int(last or first) + 1))
    tools = selected_tools()
    if os.environ.get("PEERS_SKIP_GPLEARN") or lm:
        tools = [t for t in tools if t != "gplearn"]
    print(f"| problem | threads | tool | seed | wall s | test R^2 | GPops/s | speed-up of gpcal |  (LM iterations {lm})")
    print("|---|---:|---|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as work:
        only = os.environ.get("PEERS_PROBLEMS")
        for name, x, y, n_train in problems():
            if only and name not in only.split(","):
                continue
            for t in threads:
                runs = {
                    "gpcal": lambda seed: run_gpcal(binary, x, y, n_train, t, lm, seed, work),
                    "pyoperon": lambda seed: run_pyoperon(x, y, n_train, t, lm, seed),
                    "gplearn": lambda seed: run_gplearn(x, y, n_train, t, seed),
                }
                label = {"gpcal": "gpcal", "pyoperon": "pyoperon 0.6.2", "gplearn": "gplearn 0.4.3"}
                ours = {}
                for tool in [tool for tool in runs if tool in tools]:
                    results = []
                    for seed in seeds:
                        wall, score, gpops = runs[tool](seed)
                        if tool == "gpcal":
                            ours[seed] = wall
                        results.append((wall, score))
                        gp = f"{gpops:.2f}" if gpops else ""
                        speedup = f"{wall / ours[seed]:.1f}x" if seed in ours else ""
                        print(f"| {name} | {t} | {label[tool]} | {seed} | {wall:.2f} | {score:.6f} | {gp} | {speedup} |", flush=True)
                    if len(seeds) > 1:
                        wall, score = (float(np.median([r[i] for r in results])) for i in (0, 1))
                        print(f"| {name} | {t} | {label[tool]} | median of {len(seeds)} | {wall:.2f} | {score:.6f} | | |", flush=True)

if __name__ == "__main__":
    main()
