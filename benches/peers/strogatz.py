"""The ODE-Strogatz problems of SRBench (La Cava et al.: seven two-state
systems from Strogatz's "Nonlinear Dynamics and Chaos", each state's
derivative one regression problem), data generated here the way the
benchmark's `simulate_ode.m` made its files: four trajectories per system from
initial conditions drawn as it draws them, 100 samples 0.1 apart, the target
the derivative at each sampled state. Our own draw of the initial conditions,
not the published files (they are not on a package registry).
"""

import hashlib

import numpy as np
import sympy
from scipy.integrate import solve_ivp

TRAJECTORIES, SAMPLES, STEP = 4, 100, 0.1
# MATLAB's wgn(1, 1, p) is Gaussian noise of power p dBW: variance 10^(p/10).
_SD_1DBW, _SD_01DBW = 10 ** (1 / 20), 10 ** (0.1 / 20)


def _around(x, y):
    return lambda rng: [x + _SD_1DBW * rng.standard_normal(), y + _SD_01DBW * rng.standard_normal()]


# name, the two derivatives in x0 and x1 (sympy syntax), the initial conditions.
SYSTEMS = [
    ("bacres", ["20 - x0 - x0*x1/(1 + 0.5*x0**2)", "10 - x0*x1/(1 + 0.5*x0**2)"], _around(5, 10)),
    ("barmag", ["0.5*sin(x0 - x1) - sin(x0)", "0.5*sin(x1 - x0) - sin(x1)"],
     lambda rng: list(rng.uniform(0, 2 * np.pi, 2))),
    ("glider", ["-0.05*x0**2 - sin(x1)", "x0 - cos(x1)/x0"], _around(5, 0)),
    ("lv", ["3*x0 - 2*x0*x1 - x0**2", "2*x1 - x0*x1 - x1**2"], None),
    ("predprey", ["x0*(4 - x0 - x1/(1 + x0))", "x1*(x0/(1 + x0) - 0.075*x1)"], _around(5, 10)),
    ("shearflow", ["cos(x0)/tan(x1)", "(cos(x1)**2 + 0.1*sin(x1)**2)*sin(x0)"],
     lambda rng: [rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi / 2, np.pi / 2)]),
    ("vdp", ["10*(x1 - (x0**3/3 - x0))", "-x0/10"], lambda rng: list(rng.uniform(0, 1, 2))),
]
# Lotka-Volterra's four fixed starting points, as simulate_ode.m gives them.
_LV_STARTS = [[1, 3], [4, 1], [8, 2], [3, 3]]


def problems():
    """(name, [derivative formula in x0, x1], system) per problem, named as SRBench names them."""
    for system, formulas, _ in SYSTEMS:
        for k, formula in enumerate(formulas):
            yield f"strogatz_{system}{k + 1}", formula, system


def trajectories(system):
    """The system's sampled states (rows x 2), every problem of one system on
    the same states. Seeded by the system's name; a start whose trajectory
    leaves the finite numbers is drawn again (simulate_ode.m retries van der
    Pol's the same way)."""
    seed = int(hashlib.sha256(system.encode()).hexdigest()[:8], 16)
    rng = np.random.default_rng(seed)
    formulas, start_of = {s: (fs, f) for s, fs, f in SYSTEMS}[system]
    both = sympy.lambdify(sympy.symbols("x0 x1"), [sympy.sympify(f) for f in formulas], "numpy")
    derivatives = lambda a, b: np.array(both(a, b), dtype=float)
    times = np.arange(SAMPLES) * STEP
    states = []
    for i in range(TRAJECTORIES):
        for _ in range(100):
            start = _LV_STARTS[i] if start_of is None else start_of(rng)
            run = solve_ivp(lambda _t, u: derivatives(*u), (0.0, times[-1]), start, t_eval=times,
                            method="LSODA", rtol=1e-10, atol=1e-12)
            if run.success and run.y.shape[1] == SAMPLES and np.all(np.isfinite(derivatives(*run.y))):
                states.append(run.y.T)
                break
        else:
            raise RuntimeError(f"strogatz.py: no finite trajectory of {system} in 100 starts")
    rows = np.vstack(states)
    # SRBench splits each file at random: shuffle so the first rows are not one trajectory.
    return rows[rng.permutation(len(rows))]
