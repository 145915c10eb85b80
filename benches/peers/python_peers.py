"""gpcal.SymbolicRegressor and pyoperon.sklearn.SymbolicRegressor on the same
arrays in one process; prints a tab-separated table (see python_peers.sh)."""

import statistics
import sys
import time

import numpy as np
from pyoperon.sklearn import SymbolicRegressor as Operon

import gpcal
from regress_peers import GENERATIONS, MAX_DEPTH, MAX_LENGTH, POPULATION, TOURNAMENT, problems, r2

SEEDS = (1, 2, 3)


def main():
    threads = int(sys.argv[1])
    print("\t".join(["problem", "gpcal fit s", "pyoperon fit s", "speed-up", "gpcal test R^2",
                     "pyoperon test R^2", "binding overhead"]))
    for name, x, y, n_train in problems():
        x = x.astype(np.float32)
        y = y.astype(np.float32)
        ours, theirs, overhead, r2_ours, r2_theirs = [], [], [], [], []
        for seed in SEEDS:
            model = gpcal.SymbolicRegressor(
                population_size=POPULATION, generations=GENERATIONS, max_length=MAX_LENGTH,
                max_depth=MAX_DEPTH, tournament_size=TOURNAMENT, functions="add,sub,mul,div,sin,cos",
                precision="f32", n_threads=threads, random_state=seed, select="accuracy")
            start = time.perf_counter()
            model.fit(x[:n_train], y[:n_train])
            wall = time.perf_counter() - start
            ours.append(wall)
            overhead.append((wall - model.engine_seconds_) / wall)
            r2_ours.append(r2(y[n_train:], model.predict(x[n_train:])))
            peer = Operon(allowed_symbols="add,sub,mul,div,sin,cos,constant,variable",
                          population_size=POPULATION, generations=GENERATIONS, max_length=MAX_LENGTH,
                          max_depth=MAX_DEPTH, tournament_size=TOURNAMENT, n_threads=threads,
                          random_state=seed, max_evaluations=10**12)
            start = time.perf_counter()
            peer.fit(x[:n_train], y[:n_train])
            theirs.append(time.perf_counter() - start)
            r2_theirs.append(r2(y[n_train:], peer.predict(x[n_train:])))
        a, b = statistics.median(ours), statistics.median(theirs)
        print("\t".join([name, f"{a:.2f}", f"{b:.2f}", f"{b / a:.1f}x",
                         f"{statistics.median(r2_ours):.4f}", f"{statistics.median(r2_theirs):.4f}",
                         f"{100 * statistics.median(overhead):.2f} %"]))


if __name__ == "__main__":
    main()
