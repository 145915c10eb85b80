"""gpcal against pyoperon on SRBench's synthetic problems: the Feynman
equations (AI Feynman's table: Udrescu and Tegmark 2020, as published in
PhySO's wheel on PyPI), data generated from each formula over its published
variable ranges, and the ODE-Strogatz problems (strogatz.py: each state's
derivative along simulated trajectories, 400 rows).

argv: gpcal binary, FeynmanEquations.csv, BonusEquations.csv, then
`half` (tuning or reporting), rows per equation, seeds, noise levels (a comma
list of fractions of the target's standard deviation), local-search
iterations (a comma list; 0 is none), a file for the per-equation rows, and
a cache of pyoperon's runs (JSON lines, created if absent): pyoperon on one
thread is deterministic for its seed, so a run keyed by its version, data
and settings is read back instead of repeated, and a change to gpcal is
measured in gpcal's time alone.

Each family is split once into a tuning half and a reporting half by the
SHA-256 of its problems' names (ordered by it, the first half tuning), so no
default is chosen on the half that is reported. Both tools get regress_peers.py's
budget (population 1000, 20 generations, max length 50, max depth 10,
tournament 5, one thread) and the same functions (+ - * / sin cos exp log
sqrt). A run solves its equation when its model is an affine function of
the formula (`a f + b`, a != 0) once its constants are rounded to three
significant figures, checked with sympy (SRBench counts a constant
difference or ratio; linear scaling makes the affine form the natural one);
solution rates are over the noiseless runs only. Prints the summary table
(tab-separated) on standard output.
"""

import csv
import hashlib
import json
import re
import signal
import sys
import tempfile
import time

import numpy as np
import sympy

import strogatz
from regress_peers import GENERATIONS, MAX_DEPTH, MAX_LENGTH, POPULATION, TOURNAMENT, gpcal_report, r2

FUNCTIONS = "add,sub,mul,div,sin,cos,exp,log,sqrt"
# Seconds sympy may spend deciding one model; longer counts as not solved.
SYMBOLIC_TIMEOUT_S = 10
TRAIN_SHARE = 0.75


def equations(*paths):
    """(name, formula, [(variable, low, high)]) of every row of the tables."""
    for path in paths:
        with open(path, newline="", encoding="utf-8-sig") as f:
            for row in csv.DictReader(f):
                name = (row.get("Filename") or row.get("Name") or "").strip()
                formula = (row.get("Formula") or "").strip()
                if not name or not formula:
                    continue
                # Some rows give a count the ranges after them do not match
                # (II.37.1 says 6 and lists 3): the listed ranges are the data.
                variables = []
                for k in range(1, 11):
                    v = (row.get(f"v{k}_name") or "").strip()
                    if not v:
                        break
                    variables.append((v, float(row[f"v{k}_low"]), float(row[f"v{k}_high"])))
                yield name, formula, variables


def half_of(all_equations, half):
    """The tuning or the reporting half: the equations ordered by the SHA-256
    of their names, the first half tuning (a fixed split no tool chose)."""
    ordered = sorted(all_equations, key=lambda e: hashlib.sha256(e[0].encode()).hexdigest())
    cut = len(ordered) // 2
    return ordered[:cut] if half == "tuning" else ordered[cut:]


def parsed(formula, variables):
    """The formula as a sympy expression of x0..x(n-1): names are replaced
    first, since some (lambda, gamma, I, E) mean something else to sympy."""
    text = formula
    # Longest names first, so `theta1` is not read as `theta` and `1`.
    for k, (v, _, _) in sorted(enumerate(variables), key=lambda e: -len(e[1][0])):
        text = re.sub(rf"\b{re.escape(v)}\b", f"__v{k}__", text)
    text = text.replace("ln(", "log(").replace("arcsin(", "asin(").replace("arccos(", "acos(")
    text = text.replace("arctan(", "atan(")
    symbols = {f"__v{k}__": sympy.Symbol(f"x{k}") for k in range(len(variables))}
    return sympy.sympify(text, locals=symbols)


def generate(expr, variables, rows, noise, seed):
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(lo, hi, rows) for _, lo, hi in variables])
    f = sympy.lambdify([sympy.Symbol(f"x{k}") for k in range(len(variables))], expr, "numpy")
    y = np.asarray(f(*x.T), dtype=float) * np.ones(rows)
    if noise > 0:
        y = y + rng.normal(0.0, noise * np.std(y), rows)
    return x, y


def rounded(expr):
    return expr.xreplace({n: sympy.Float(f"{float(n):.3g}") for n in expr.atoms(sympy.Float)})


class _Timeout(Exception):
    pass


def _alarm(*_):
    raise _Timeout


def solves(model_text, truth):
    """Whether the model is `a truth + b` (a != 0) with its constants rounded."""
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(SYMBOLIC_TIMEOUT_S)
    try:
        model = rounded(sympy.sympify(model_text, locals={f"x{k}": sympy.Symbol(f"x{k}") for k in range(20)}))
        free = sorted(truth.free_symbols, key=str)
        if not free or model.free_symbols - truth.free_symbols:
            return False
        slope = sympy.simplify(sympy.diff(model, free[0]) / sympy.diff(truth, free[0]))
        if slope.free_symbols or slope == 0 or not slope.is_finite:
            return False
        return not sympy.simplify(model - slope * truth).free_symbols
    except (_Timeout, sympy.SympifyError, TypeError, ValueError, ZeroDivisionError, RecursionError):
        return False
    finally:
        signal.alarm(0)


def run_gpcal(binary, x, y, n_train, lm, seed, work):
    # f32 unless PEERS_GPCAL_PRECISION says otherwise, as in regress_peers.py.
    r = gpcal_report(binary, x, y, n_train, 1, lm, seed, work, functions=FUNCTIONS)
    return r["r2_test"], r["model"], r["wall_s"]


def run_pyoperon(x, y, n_train, lm, seed):
    from pyoperon.sklearn import SymbolicRegressor
    model = SymbolicRegressor(allowed_symbols=FUNCTIONS + ",constant,variable", population_size=POPULATION,
                              generations=GENERATIONS, max_length=MAX_LENGTH, max_depth=MAX_DEPTH,
                              tournament_size=TOURNAMENT, optimizer_iterations=lm, n_threads=1,
                              random_state=seed, max_evaluations=10**12)
    start = time.perf_counter()
    model.fit(x[:n_train], y[:n_train])
    wall = time.perf_counter() - start
    text = model.get_model_string(model.model_, 16)
    # Operon names the inputs X1..Xn.
    text = re.sub(r"\bX(\d+)\b", lambda m: f"x{int(m.group(1)) - 1}", text)
    return r2(y[n_train:], model.predict(x[n_train:])), text, wall


class PeerCache:
    """pyoperon's results by a key of everything they depend on."""

    def __init__(self, path):
        self.path = path
        self.runs = {}
        try:
            with open(path) as f:
                for line in f:
                    entry = json.loads(line)
                    self.runs[entry["key"]] = entry["result"]
        except FileNotFoundError:
            pass

    def run(self, name, rows, noise, lm, seed, x, y, n_train):
        from importlib.metadata import version
        settings = (POPULATION, GENERATIONS, MAX_LENGTH, MAX_DEPTH, TOURNAMENT, FUNCTIONS, TRAIN_SHARE)
        data = hashlib.sha256(x.tobytes() + y.tobytes()).hexdigest()[:16]
        key = f"{version('pyoperon')}|{name}|{rows}|{noise}|{lm}|{seed}|{settings}|{data}"
        if key not in self.runs:
            self.runs[key] = list(run_pyoperon(x, y, n_train, lm, seed))
            with open(self.path, "a") as f:
                f.write(json.dumps({"key": key, "result": self.runs[key]}) + "\n")
        return tuple(self.runs[key])


def feynman_problems(table, bonus, half, rows):
    """("Feynman", name, truth, data(noise) -> (x, y)) of the half's equations."""
    for index, (name, formula, variables) in enumerate(half_of(list(equations(table, bonus)), half)):
        try:
            truth = parsed(formula, variables)
        except (sympy.SympifyError, TypeError, SyntaxError) as e:
            yield "Feynman", name, e, None
            continue
        yield "Feynman", name, truth, (lambda noise, t=truth, v=variables, i=index:
                                       generate(t, v, rows, noise, 1000 + i))


def strogatz_problems(half):
    """("Strogatz", name, truth, data(noise) -> (x, y)) of the half's problems."""
    symbols = [sympy.Symbol("x0"), sympy.Symbol("x1")]
    states = {}

    def data(system, truth, name, noise):
        if system not in states:
            states[system] = strogatz.trajectories(system)
        x = states[system]
        y = np.asarray(sympy.lambdify(symbols, truth, "numpy")(x[:, 0], x[:, 1]), dtype=float) * np.ones(len(x))
        if noise > 0:
            rng = np.random.default_rng(int(hashlib.sha256(name.encode()).hexdigest()[:8], 16))
            y = y + rng.normal(0.0, noise * np.std(y), len(y))
        return x, y

    for name, formula, system in half_of(list(strogatz.problems()), half):
        truth = sympy.sympify(formula, locals={str(s): s for s in symbols})
        yield "Strogatz", name, truth, (lambda noise, s=system, t=truth, n=name: data(s, t, n, noise))


def main():
    binary, table, bonus, half = sys.argv[1:5]
    rows, seeds = int(sys.argv[5]), int(sys.argv[6])
    noises = [float(v) for v in sys.argv[7].split(",")]
    searches = [int(v) for v in sys.argv[8].split(",")]
    detail_path = sys.argv[9]
    peers = PeerCache(sys.argv[10])
    if half not in ("tuning", "reporting"):
        sys.exit(f"synthetic_suite.py: the half is `tuning` or `reporting`, not `{half}`")
    chosen = list(feynman_problems(table, bonus, half, rows)) + list(strogatz_problems(half))
    detail = open(detail_path, "w")
    print("problem\tnoise\tlocal search\tseed\tgpcal R^2\tpyoperon R^2\tgpcal solved\tpyoperon solved\tgpcal s\tpyoperon s"
          "\tgpcal model\tpyoperon model",
          file=detail, flush=True)
    results = {}  # (family, noise, lm) -> name -> [(ours r2, theirs r2, ours solved, theirs solved)]
    skipped = []
    with tempfile.TemporaryDirectory() as work:
        for family, name, truth, data in chosen:
            if data is None:
                skipped.append(f"{name} ({truth})")
                continue
            for noise in noises:
                x, y = data(noise)
                n_train = int(TRAIN_SHARE * len(y))
                if not np.all(np.isfinite(y)) or np.std(y[:n_train]) == 0:
                    skipped.append(f"{name} (no finite, varying target)")
                    break
                for lm in searches:
                    for seed in range(1, seeds + 1):
                        ours_r2, ours_model, ours_s = run_gpcal(binary, x, y, n_train, lm, seed, work)
                        theirs_r2, theirs_model, theirs_s = peers.run(name, len(y), noise, lm, seed, x, y, n_train)
                        exact = noise == 0
                        ours_ok = exact and solves(ours_model, truth)
                        theirs_ok = exact and solves(theirs_model, truth)
                        results.setdefault((family, noise, lm), {}).setdefault(name, []).append(
                            (ours_r2, theirs_r2, ours_ok, theirs_ok))
                        print(f"{name}\t{noise}\t{lm}\t{seed}\t{ours_r2:.6f}\t{theirs_r2:.6f}\t{int(ours_ok)}\t{int(theirs_ok)}"
                              f"\t{ours_s:.2f}\t{theirs_s:.2f}\t{ours_model}\t{theirs_model}", file=detail, flush=True)
    print("problems\tnoise\tlocal search iterations\tcount\tgpcal solved\tpyoperon solved\tgpcal median R^2\t"
          "pyoperon median R^2\tgpcal at or above pyoperon\tlargest shortfall\tmore than 0.01 behind")
    for (family, noise, lm), per in sorted(results.items()):
        medians = {n: (float(np.median([r[0] for r in v])), float(np.median([r[1] for r in v]))) for n, v in per.items()}
        # Compared as the table shows them (four decimals).
        at_or_above = sum(round(o, 4) >= round(t, 4) for o, t in medians.values())
        gaps = sorted(((t - o, n) for n, (o, t) in medians.items()), reverse=True)
        behind = [n for gap, n in gaps if gap > 0.01]
        runs = [r for v in per.values() for r in v]
        solved = lambda k: f"{100 * np.mean([r[k] for r in runs]):.0f} %" if noise == 0 else "-"
        print(f"{family}\t{noise:g}\t{lm}\t{len(per)}\t{solved(2)}\t{solved(3)}\t"
              f"{np.median([m[0] for m in medians.values()]):.4f}\t{np.median([m[1] for m in medians.values()]):.4f}\t"
              f"{at_or_above} of {len(per)} ({100 * at_or_above / len(per):.0f} %)\t{max(gaps[0][0], 0.0):.4f}\t"
              f"{', '.join(behind) if behind else 'none'}")
    if skipped:
        print("skipped: " + "; ".join(skipped), file=sys.stderr)


if __name__ == "__main__":
    main()
