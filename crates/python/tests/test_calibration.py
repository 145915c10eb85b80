"""gpcal.calibrate and CalibrationModel: `gpcal calibrate` on arrays."""

import pathlib
import pickle
import subprocess

import numpy as np
import pytest

import gpcal
from test_regressor import gpcal_binary

DEMO = pathlib.Path(__file__).resolve().parents[3] / "data" / "puma560-measurements.csv"


def demo():
    table = np.genfromtxt(DEMO, delimiter=",", names=True)
    q = np.column_stack([table[f"q{i}_rad"] for i in range(1, 7)])
    positions = np.column_stack([table[a] for a in ("x_m", "y_m", "z_m")])
    std = np.column_stack([table[a] for a in ("std_x_m", "std_y_m", "std_z_m")])
    return q, positions, std


def test_the_best_model_is_the_file_the_cli_writes(tmp_path):
    binary = gpcal_binary()
    if binary is None:
        pytest.skip("no gpcal binary (build it with `cargo build -p gpcal-cli` or set GPCAL_BIN)")
    q, positions, std = demo()
    robot = gpcal.Robot("puma560")
    result = gpcal.calibrate(robot, q, positions, std=std, methods="nominal,parametric")
    assert [m["method"] for m in result.table] == ["nominal", "parametric"]
    assert result.best == "parametric"
    assert result.table[1]["val_rms_mm"] < result.table[0]["val_rms_mm"] / 3
    out = tmp_path / "model.json"
    subprocess.run([str(binary), "calibrate", "--robot", "puma560", "--data", str(DEMO), "--method",
                    "nominal,parametric", "--quiet", "-o", str(out)], check=True, capture_output=True)
    assert out.read_text() == result.model.to_json()
    assert {p["name"] for p in result.model.parameters} >= {"j2.a", "base.x"}


def test_apply_reaches_the_tool_targets_and_models_round_trip(tmp_path):
    q, positions, std = demo()
    robot = gpcal.Robot("puma560")
    model = gpcal.calibrate(robot, q, positions, std=std, methods="parametric").model
    calibrated = model.robot
    targets = calibrated.fk(q[:20])
    joints, reached, why = model.apply(targets, near=list(q[0]))
    assert reached.all() and all(w == "" for w in why)
    np.testing.assert_allclose(calibrated.fk(joints)[:, :3, 3], targets[:, :3, 3], atol=1e-6)
    one, ok, reason = model.apply(targets[0], near=list(q[0]))
    assert ok and reason == "" and one.shape == (6,)
    far = targets[0].copy()
    far[:3, 3] = [9.0, 9.0, 9.0]
    _, ok, reason = model.apply(far)
    assert not ok and "out of reach" in reason
    path = tmp_path / "m.json"
    model.save(path)
    again = gpcal.load_model(path)
    np.testing.assert_array_equal(again.apply(targets, near=list(q[0]))[0], joints)
    back = pickle.loads(pickle.dumps(model))
    assert back.to_json() == model.to_json()
    with pytest.raises(ValueError, match="targets of a marker need point"):
        model.apply(targets, marker="A")
    with pytest.raises(ValueError, match="frame"):
        model.apply(targets, frame="world")


def test_bad_arrays_are_named():
    q, positions, std = demo()
    robot = gpcal.Robot("puma560")
    bad = positions.copy()
    bad[4, 1] = np.nan
    with pytest.raises(ValueError, match=r"line 6, column `y_m`"):
        gpcal.calibrate(robot, q, bad, methods="parametric")
    with pytest.raises(ValueError, match="positions has 10 rows, q has 300"):
        gpcal.calibrate(robot, q, positions[:10], methods="parametric")
    with pytest.raises(ValueError, match=r"q must be \(N, 6\)"):
        gpcal.calibrate(robot, q[:, :5], positions)
    with pytest.raises(ValueError, match="not a calibration setting"):
        gpcal.calibrate(robot, q, positions, methods="hybrid", colour="red")
    with pytest.raises(ValueError, match="unknown method"):
        gpcal.calibrate(robot, q, positions, methods="magic")


def test_an_evolved_method_runs_from_python():
    q, positions, std = demo()
    robot = gpcal.Robot("puma560")
    result = gpcal.calibrate(robot, q, positions, std=std, methods="parametric,hybrid",
                             population_size=60, generations=3, random_state=2)
    hybrid = result.table[1]
    assert hybrid["method"] == "hybrid" and np.isfinite(hybrid["val_rms_mm"])
