"""gpcal.calibrate and CalibrationModel: `gpcal calibrate` on arrays."""

import pathlib
import json
import pickle
import subprocess

import numpy as np
import pytest

import gpcal
from test_regressor import gpcal_binary, interrupted_run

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
    with pytest.raises(ValueError, match="precision: `f16` is not f32 or f64"):
        gpcal.calibrate(robot, q, positions, methods="hybrid", precision="f16")
    with pytest.raises(ValueError, match="unknown method"):
        gpcal.calibrate(robot, q, positions, methods="magic")
    with pytest.raises(ValueError, match="validate: give a dict of arrays"):
        gpcal.calibrate(robot, q, positions, methods="parametric", validate=3)
    with pytest.raises(ValueError, match="cannot read"):
        gpcal.calibrate(robot, q, positions, methods="parametric", validate="/nonexistent/poses.csv")


def test_an_evolved_method_runs_from_python():
    q, positions, std = demo()
    robot = gpcal.Robot("puma560")
    result = gpcal.calibrate(robot, q, positions, std=std, methods="parametric,hybrid",
                             population_size=60, generations=3, random_state=2)
    hybrid = result.table[1]
    assert hybrid["method"] == "hybrid" and np.isfinite(hybrid["val_rms_mm"])
    # The search's precision and the local search's row sample are settings
    # too: in f64 on every row the run is another, equally finite one.
    wide = gpcal.calibrate(robot, q, positions, std=std, methods="hybrid",
                           population_size=60, generations=3, random_state=2,
                           precision="f64", local_search_rows=0)
    assert np.isfinite(wide.table[0]["val_rms_mm"])


def test_validation_poses_from_arrays_a_simulation_or_a_file_match_the_cli(tmp_path):
    robot = gpcal.Robot("puma560")
    fit = gpcal.simulate(robot, poses=80, seed=11)
    # Other poses of the same twin: its truth, measured elsewhere in the workspace.
    q_other, t_other = fit.twin.sample(40, seed=12)
    other = fit.twin.measure(q_other, t_other, seed=12)
    fit_csv, other_csv = tmp_path / "fit.csv", tmp_path / "other.csv"
    fit.save(fit_csv)
    other.save(other_csv)
    models = [
        gpcal.calibrate(robot, **fit.calibration_arrays(), methods="nominal,parametric", validate=v).model
        for v in (other, other.calibration_arrays(), other_csv)
    ]
    assert models[0].to_json() == models[1].to_json() == models[2].to_json()
    result = gpcal.calibrate(robot, **fit.calibration_arrays(), methods="nominal,parametric", validate=other)
    assert result.report["split"] == "validation poses of the validation arrays"
    assert (result.report["fit_poses"], result.report["validation_poses"]) == (80, 40)
    binary = gpcal_binary()
    if binary is None:
        pytest.skip("no gpcal binary (build it with `cargo build -p gpcal-cli` or set GPCAL_BIN)")
    out = tmp_path / "model.json"
    subprocess.run([str(binary), "calibrate", "--robot", "puma560", "--data", str(fit_csv), "--validate",
                    str(other_csv), "--method", "nominal,parametric", "--quiet", "-o", str(out)],
                   check=True, capture_output=True)
    # The same fit and scores; the file's label for the data differs (a path, not "the arrays").
    cli = json.loads(out.read_text())
    ours = json.loads(models[0].to_json())
    assert cli["parameters"] == ours["parameters"]
    assert cli["robot"] == ours["robot"]


def test_extra_inputs_reach_the_layers_and_apply():
    robot = gpcal.Robot("puma560")
    sim = gpcal.simulate(robot, poses=60, seed=4, errors="geometric,thermal")
    extra = {"temperature_c": sim.temperatures}
    result = gpcal.calibrate(robot, **sim.calibration_arrays(), extra=extra, methods="hybrid",
                             gp_inputs="joints,extra", population_size=40, generations=2)
    model = result.model
    targets = robot.fk(sim.q[:5])
    assert json.loads(model.to_json())["correction"]["extra_names"] == ["temperature_c"]
    with pytest.raises(ValueError, match="the model reads extra inputs"):
        model.apply(targets)
    q, reached, _ = model.apply(targets, extra={"temperature_c": sim.temperatures[:5]})
    assert reached.all()
    with pytest.raises(ValueError, match="one per target"):
        model.apply(targets, extra={"temperature_c": sim.temperatures[:4]})
    with pytest.raises(ValueError, match="extra `speed`: the model reads no such input"):
        model.apply(targets, extra={"speed": np.ones(5), "temperature_c": sim.temperatures[:5]})
    with pytest.raises(ValueError, match="temperature_c"):
        gpcal.calibrate(robot, **sim.calibration_arrays(), extra={"temperature_c": sim.temperatures[:3]},
                        methods="parametric")


def test_progress_reaches_a_callback_and_an_exception_in_it_ends_the_calibration(caplog):
    import logging

    q, positions, std = demo()
    robot = gpcal.Robot("puma560")
    events = []
    gpcal.calibrate(robot, q, positions, methods="parametric,gp-forward", population_size=40,
                    generations=3, callback=events.append)
    methods = [e["method"] for e in events if e["kind"] == "method"]
    assert methods == ["parametric", "gp-forward"]
    generations = [e for e in events if e["kind"] == "generations"]
    assert generations and all(0 < e["done"] <= e["total"] for e in generations)
    with caplog.at_level(logging.INFO, logger="gpcal"):
        gpcal.calibrate(robot, q, positions, methods="parametric", verbose=True)
    assert any("method 1/1: parametric" in r.message for r in caplog.records)

    def fail(event):
        if event["kind"] == "generations":
            raise RuntimeError("enough")

    with pytest.raises(ValueError, match="the callback raised RuntimeError: enough"):
        gpcal.calibrate(robot, q, positions, methods="gp-forward", population_size=40, generations=50,
                        callback=fail)


def test_ctrl_c_ends_a_calibration_early_with_a_model():
    code = (
        "import warnings, gpcal\n"
        "sim = gpcal.simulate(gpcal.Robot('puma560'), poses=150, seed=2, errors='all')\n"
        "print('start', flush=True)\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        "    r = gpcal.calibrate(gpcal.Robot('puma560'), **sim.calibration_arrays(), methods='gp-forward',\n"
        "                        population_size=300, generations=100000)\n"
        "print('warned', len(caught), 'best', r.best, flush=True)\n"
    )
    out = interrupted_run(code, 3.0)
    assert "warned 1 best gp-forward" in out, out


def test_evaluate_scores_a_model_as_its_calibration_did():
    q, positions, std = demo()
    validation = dict(q=q[200:], positions=positions[200:], std=std[200:])
    result = gpcal.calibrate(gpcal.Robot("puma560"), q[:200], positions[:200], std=std[:200],
                             methods="parametric", validate=validation)
    report = result.model.evaluate(**validation)
    assert report["poses"] == 100
    assert report["val_mean_mm"] == pytest.approx(result.table[0]["val_mean_mm"], abs=1e-9)
    with pytest.raises(ValueError, match="q"):
        result.model.evaluate(q[:5, :3], positions[:5])
