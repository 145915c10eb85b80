"""Time pyoperon's evaluator on programs and data saved by `gpcal bench vm`.

Usage: python vm_pyoperon.py PROGRAMS.txt DATA.csv [REPEATS]
Prints one JSON object: seconds (best pass over all programs), node_rows
(sum of pyoperon's own tree length x rows) and gpops.
"""

import json
import sys
import time

import numpy as np
import pyoperon as op


def main() -> None:
    programs_path, data_path = sys.argv[1], sys.argv[2]
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    with open(data_path) as f:
        names = f.readline().strip().split(",")
    # pyoperon's Dataset views this array without copying: keep it alive.
    values = np.asfortranarray(np.loadtxt(data_path, delimiter=",", skiprows=1, dtype=np.float32, ndmin=2))
    dataset = op.Dataset(values)
    # Columns keep their order; map gpcal's header names onto pyoperon's variables.
    by_index = sorted(dataset.Variables, key=lambda v: v.Index)
    variables = {name: v.Hash for name, v in zip(names, by_index)}
    with open(programs_path) as f:
        trees = [op.InfixParser.Parse(line.strip(), variables) for line in f if line.strip()]
    rows = dataset.Rows
    whole = op.Range(0, rows)
    node_rows = sum(t.Length for t in trees) * rows
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for tree in trees:
            op.Evaluate(tree, dataset, whole)
        best = min(best, time.perf_counter() - start)
    print(json.dumps({
        "system": f"pyoperon {op.__version__ if hasattr(op, '__version__') else ''}".strip(),
        "programs": len(trees),
        "rows": rows,
        "seconds": best,
        "node_rows": node_rows,
        "gpops": node_rows / best / 1e9,
    }))


if __name__ == "__main__":
    main()
