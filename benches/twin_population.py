"""The seed paper's method and the hybrid on arms they were not tuned on: a
population of twins per built-in robot, each with randomly drawn error
kinds and magnitudes, calibrated from measured poses and scored end to end.

    python twin_population.py TWINS_PER_ROBOT FIT_POSES TEST_POSES > table.tsv

For each twin: `FIT_POSES` random poses measured (the tracker's noise, the
temperature drifting when the twin has thermal errors); every method fitted
on them at gpcal's defaults; then `TEST_POSES` other marker poses the twin
reaches are the targets, each method's model commands them, and the hidden
arm is run at those commands. Removal is 1 - (method's mean miss) /
(registered nominal model's mean miss). The population's seeds start at
POPULATION_SEED, apart from every seed the tests use.
"""

import json
import sys

import numpy as np

import gpcal

POPULATION_SEED = 7_000_000
METHODS = ["nominal", "parametric", "gp-inverse", "hybrid"]


def draw(robot_index, twin_index):
    """Error kinds and sizes of one twin, and the seed it is drawn from."""
    seed = POPULATION_SEED + 1000 * robot_index + twin_index
    rng = np.random.default_rng(seed)
    loguniform = lambda low, high: float(np.exp(rng.uniform(np.log(low), np.log(high))))
    kinds = ["geometric"] + [k for k in ("compliance", "gear", "thermal", "backlash") if rng.random() < 0.6]
    settings = dict(
        errors=",".join(kinds),
        length_sigma_mm=loguniform(0.05, 0.5),
        angle_sigma_deg=loguniform(0.005, 0.05),
        compliance_mrad=loguniform(0.05, 0.5),
        compliance_spread=3.0,
        gear_deg=loguniform(0.002, 0.02),
        gear_max_order=6,
        backlash_deg=loguniform(0.005, 0.03),
        marker_mm=(rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(50, 200)),
    )
    return seed, settings


def score(robot, twin, seed, fit_poses, test_poses):
    """Each method's mean miss (mm) on the test targets."""
    q, temperatures = twin.sample(fit_poses, seed)
    measured = twin.measure(q, temperatures, seed)
    q_test, _ = twin.sample(test_poses, seed + 500_000)
    # Tested warm, at the temperature the fit saw last.
    warm = float(temperatures[-1])
    t_test = np.full(test_poses, warm)
    targets = twin.reached(q_test, temperature=warm)
    misses = {}
    for method in METHODS:
        result = gpcal.calibrate(robot, **measured.calibration_arrays(),
                                 extra={"temperature_c": measured.temperatures}, methods=method,
                                 holdout=0.2, random_state=1)
        model = result.model
        correction = json.loads(model.to_json()).get("correction") or {}
        extra = {"temperature_c": t_test} if correction.get("extra_names") else None
        commands, reached, _ = model.apply(targets, frame="measurement", point="marker", extra=extra)
        landed = twin.reached(commands[reached], temperature=warm)
        miss = np.linalg.norm(landed[:, :3, 3] - targets[reached][:, :3, 3], axis=1)
        misses[method] = float(miss.mean() * 1e3)
    return misses


def main():
    per_robot, fit_poses, test_poses = (int(a) for a in sys.argv[1:4])
    names = gpcal.Robot.builtins()
    print("\t".join(["robot", "twins", "nominal median mm", "parametric median mm",
                     "gp-inverse removed median", "gp-inverse removed worst decile",
                     "hybrid median mm", "hybrid / parametric worst decile"]))
    everyone = []
    for r, name in enumerate(names):
        robot = gpcal.Robot(name)
        rows = []
        for i in range(per_robot):
            seed, settings = draw(r, i)
            try:
                twin = gpcal.Twin(robot, seed=seed, **settings)
            except ValueError:
                # A description without masses cannot bend under gravity.
                settings["errors"] = settings["errors"].replace(",compliance", "")
                twin = gpcal.Twin(robot, seed=seed, **settings)
            m = score(robot, twin, seed, fit_poses, test_poses)
            rows.append(m)
            print(f"# {name} twin {i} ({settings['errors']}): " +
                  ", ".join(f"{k} {v:.4f}" for k, v in m.items()), file=sys.stderr, flush=True)
        everyone += rows
        print("\t".join([name, str(len(rows))] + summary(rows)), flush=True)
    print("\t".join(["all", str(len(everyone))] + summary(everyone)), flush=True)


def summary(rows):
    nominal = np.array([m["nominal"] for m in rows])
    parametric = np.array([m["parametric"] for m in rows])
    inverse = np.array([m["gp-inverse"] for m in rows])
    hybrid = np.array([m["hybrid"] for m in rows])
    removed = 1 - inverse / nominal
    return [f"{np.median(nominal):.3f}", f"{np.median(parametric):.3f}",
            f"{np.median(removed) * 100:.0f} %", f"{np.quantile(removed, 0.1) * 100:.0f} %",
            f"{np.median(hybrid):.3f}", f"{np.quantile(hybrid / parametric, 0.9):.2f}"]


if __name__ == "__main__":
    main()
