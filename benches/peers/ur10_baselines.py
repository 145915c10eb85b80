"""gpcal's calibrations against two baselines on the real UR10 series, on
the same splits: a plain DH least-squares fit (24 DH offsets, the tracker's
base frame and the marker on the flange, Levenberg-Marquardt from SciPy),
and a black box (scikit-learn's extra-trees regressor) fitted to the DH
fit's residuals from the joint angles.

    python ur10_baselines.py A.csv D.csv SUBSET SEEDS > table.tsv

A.csv and D.csv are `gpcal import ipa` files of Series A (grid) and D (ISO
cubes). A is subsampled to SUBSET poses (seeded) to keep a run short. Each
row of the table is one case (series and split seed), with the mean
position error (mm) of every method on its validation poses. The two
series were measured with the tracker and the marker placed differently
(their registrations differ by metres and degrees), so a cross-series case
fits on one series, registers every model anew on half of the other's poses
(base frame and marker; the robot's calibration kept) and scores it on the
other half.
"""

import sys

import numpy as np
from scipy.optimize import least_squares
from sklearn.ensemble import ExtraTreesRegressor

import gpcal

UR10 = gpcal.Robot("ur10")


def load(path):
    table = np.genfromtxt(path, delimiter=",", names=True)
    q = np.column_stack([table[f"q{i}_rad"] for i in range(1, 7)])
    xyz = np.column_stack([table[a] for a in ("x_m", "y_m", "z_m")])
    # Series A has no per-pose uncertainties; D has the tracker's.
    names = ("std_x_m", "std_y_m", "std_z_m")
    std = np.column_stack([table[a] for a in names]) if names[0] in table.dtype.names else None
    return dict(q=q, positions=xyz, std=std, temperature=table["temperature_c"])


def take(data, rows):
    return {k: None if v is None else v[rows] for k, v in data.items()}


# ---- plain DH least squares -------------------------------------------------

def nominal_dh():
    """(d, a, alpha) per joint from the built-in description (offsets are 0)."""
    import tomllib

    joints = tomllib.loads(UR10.to_toml())["joint"]
    return np.array([[j["dh"]["d"], j["dh"]["a"], j["dh"]["alpha"]] for j in joints])


def rotation(w):
    """Rotation matrix of the rotation vector w (Rodrigues)."""
    angle = np.linalg.norm(w)
    if angle < 1e-15:
        return np.eye(3)
    k = w / angle
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def flange_points(q, dh, theta_offsets, marker):
    """Marker positions in the robot's base frame, vectorised over poses."""
    n = q.shape[0]
    T = np.tile(np.eye(4), (n, 1, 1))
    for i in range(6):
        d, a, alpha = dh[i]
        th = q[:, i] + theta_offsets[i]
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(alpha), np.sin(alpha)
        A = np.zeros((n, 4, 4))
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, -st * ca, st * sa, a * ct
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = st, ct * ca, -ct * sa, a * st
        A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sa, ca, d
        A[:, 3, 3] = 1
        T = T @ A
    return T[:, :3, :3] @ marker + T[:, :3, 3]


def kabsch(p, m):
    """R, t minimising |R p + t - m|."""
    pc, mc = p.mean(0), m.mean(0)
    H = (p - pc).T @ (m - mc)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1, 1, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return R, mc - R @ pc


class DhLeastSquares:
    """24 DH parameters (theta offset, d, a, alpha per joint), the base frame
    and the marker position, all fitted by Levenberg-Marquardt on positions."""

    def fit(self, q, measured):
        dh0 = nominal_dh()
        marker0 = np.zeros(3)
        R0, t0 = kabsch(flange_points(q, dh0, np.zeros(6), marker0), measured)
        self.R0 = R0

        def unpack(x):
            theta = x[0:6]
            dh = dh0 + x[6:24].reshape(6, 3)
            R = rotation(x[24:27]) @ R0
            return theta, dh, R, x[27:30], x[30:33]

        def residual(x):
            theta, dh, R, t, marker = unpack(x)
            return ((flange_points(q, dh, theta, marker) @ R.T + t) - measured).ravel()

        x0 = np.concatenate([np.zeros(24), np.zeros(3), t0, marker0])
        fit = least_squares(residual, x0, method="lm", x_scale="jac", max_nfev=2000)
        self.params = unpack(fit.x)
        return self

    def predict(self, q):
        theta, dh, R, t, marker = self.params
        return flange_points(q, dh, theta, marker) @ R.T + t

    def reregistered(self, q, measured):
        """This fit in another setup: the base frame and the marker fitted
        anew on `measured` (the other tracker frame), the DH parameters kept."""
        theta, dh, R, t, marker = self.params
        R0, t0 = kabsch(flange_points(q, dh, theta, marker), measured)

        def unpack(x):
            return rotation(x[0:3]) @ R0, x[3:6], x[6:9]

        def residual(x):
            R, t, m = unpack(x)
            return ((flange_points(q, dh, theta, m) @ R.T + t) - measured).ravel()

        fit = least_squares(residual, np.concatenate([np.zeros(3), t0, marker]), method="lm",
                            x_scale="jac", max_nfev=2000)
        moved = DhLeastSquares()
        moved.R0 = R0
        moved.params = (theta, dh) + unpack(fit.x)
        return moved


def mean_mm(predicted, measured):
    return float(np.linalg.norm(predicted - measured, axis=1).mean() * 1e3)


# ---- one case ----------------------------------------------------------------

def case(fit, val):
    """Every method's mean validation error (mm)."""
    out = {}
    result = gpcal.calibrate(UR10, fit["q"], fit["positions"], std=fit["std"],
                             methods="nominal,parametric,gp-inverse,hybrid",
                             validate=dict(q=val["q"], positions=val["positions"], std=val["std"]),
                             random_state=1)
    for row in result.table:
        out[row["method"]] = row["val_mean_mm"]
    dh = DhLeastSquares().fit(fit["q"], fit["positions"])
    out["dh-lsq"] = mean_mm(dh.predict(val["q"]), val["positions"])
    # The black box: residuals of the DH fit from the joint angles (sin and
    # cos of each, as the residual is periodic in them).
    features = lambda q: np.column_stack([q, np.sin(q), np.cos(q)])
    trees = ExtraTreesRegressor(n_estimators=300, min_samples_leaf=2, random_state=0, n_jobs=-1)
    trees.fit(features(fit["q"]), fit["positions"] - dh.predict(fit["q"]))
    boxed = dh.predict(val["q"]) + trees.predict(features(val["q"]))
    out["extra-trees"] = mean_mm(boxed, val["positions"])
    return out


def cross_case(fit, register, val):
    """Fitted on one series, registered anew on `register` poses of another
    (its tracker frame and marker) and scored on its `val` poses: every
    method's mean validation error (mm). The black box's residuals are
    vectors in the first series' frame: carried into the robot's frame and
    out into the other's."""
    out = {}
    arrays = lambda d: dict(q=d["q"], positions=d["positions"], std=d["std"])
    for method in ("nominal", "parametric", "gp-inverse", "hybrid"):
        # Scored on the other series' registration poses (a score not used):
        # without validation poses gpcal would hold out a share of `fit`
        # and fit on fewer poses than the baselines.
        model = gpcal.calibrate(UR10, **arrays(fit), methods=method, validate=arrays(register),
                                random_state=1).model
        moved = model.reregistered(**arrays(register))
        out[method] = moved.evaluate(**arrays(val))["val_mean_mm"]
    dh = DhLeastSquares().fit(fit["q"], fit["positions"])
    there = dh.reregistered(register["q"], register["positions"])
    out["dh-lsq"] = mean_mm(there.predict(val["q"]), val["positions"])
    features = lambda q: np.column_stack([q, np.sin(q), np.cos(q)])
    trees = ExtraTreesRegressor(n_estimators=300, min_samples_leaf=2, random_state=0, n_jobs=-1)
    trees.fit(features(fit["q"]), fit["positions"] - dh.predict(fit["q"]))
    R_fit, R_there = dh.params[2], there.params[2]
    residual = trees.predict(features(val["q"])) @ R_fit @ R_there.T
    out["extra-trees"] = mean_mm(there.predict(val["q"]) + residual, val["positions"])
    return out


def main():
    a_path, d_path, subset, seeds = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    series = {"A": load(a_path), "D": load(d_path)}
    rng = np.random.default_rng(0)
    series["A"] = take(series["A"], np.sort(rng.choice(len(series["A"]["q"]), subset, replace=False)))
    methods = ["nominal", "parametric", "gp-inverse", "hybrid", "dh-lsq", "extra-trees"]
    print("\t".join(["case", "fit poses", "validation poses"] + methods + ["hybrid / extra-trees"]))

    def emit(name, fit, val, register=None):
        out = case(fit, val) if register is None else cross_case(fit, register, val)
        cells = [name, str(len(fit["q"])), str(len(val["q"]))]
        cells += [f"{out[m]:.3f}" for m in methods]
        cells += [f"{out['hybrid'] / out['extra-trees']:.2f}"]
        print("\t".join(cells), flush=True)

    for name in ("D", "A"):
        data = series[name]
        n = len(data["q"])
        for seed in range(1, seeds + 1):
            order = np.random.default_rng(seed).permutation(n)
            fit, val = take(data, np.sort(order[: n // 2])), take(data, np.sort(order[n // 2:]))
            emit(f"{name} 50/50 seed {seed}", fit, val)
    # Across series: fitted on one's fitting half, registered anew on the
    # other's first half (its tracker frame and marker), scored on its second.
    for source, target in (("A", "D"), ("D", "A")):
        for seed in range(1, seeds + 1):
            halves = []
            for name in (source, target):
                n = len(series[name]["q"])
                order = np.random.default_rng(seed).permutation(n)
                halves.append((take(series[name], np.sort(order[: n // 2])),
                               take(series[name], np.sort(order[n // 2:]))))
            (fit, _), (register, val) = halves
            emit(f"fit {source}, registered and scored on {target}, seed {seed}", fit, val, register)


if __name__ == "__main__":
    main()
