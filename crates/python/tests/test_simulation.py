"""gpcal.Twin and gpcal.simulate: twins as `gpcal simulate` draws them."""

import pickle
import subprocess

import numpy as np
import pytest

import gpcal
from test_regressor import gpcal_binary


def test_simulate_writes_what_the_cli_writes(tmp_path):
    binary = gpcal_binary()
    if binary is None:
        pytest.skip("no gpcal binary (build it with `cargo build -p gpcal-cli` or set GPCAL_BIN)")
    robot = gpcal.Robot("puma560")
    for flags, options in [
        ([], {}),
        (["--errors", "all", "--orientation", "--noise-mm", "0.02", "--marker-mm", "10,-20,150"],
         dict(errors="all", orientation=True, noise_mm=0.02, marker_mm=(10, -20, 150))),
        (["--errors", "geometric,backlash", "--backlash-deg", "0.03"],
         dict(errors="geometric,backlash", backlash_deg=0.03)),
        (["--marker", "a=0,0,100", "--marker", "b=50,0,80"],
         dict(markers={"a": (0, 0, 100), "b": (50, 0, 80)})),
    ]:
        sim = gpcal.simulate(robot, poses=40, seed=7, **options)
        out, truth = tmp_path / "sim.csv", tmp_path / "truth.toml"
        subprocess.run([str(binary), "simulate", "--robot", "puma560", "--poses", "40", "--seed", "7",
                        *flags, "--quiet", "-o", str(out), "--save-truth", str(truth)],
                       check=True, capture_output=True)
        assert sim.to_csv() == out.read_text(), flags
        assert sim.twin.truth() == truth.read_text(), flags


def test_measurements_are_the_hidden_arm_plus_noise():
    robot = gpcal.Robot("ur10")
    sim = gpcal.simulate(robot, poses=30, seed=2, errors="geometric,gear", noise_mm=0.0)
    assert sim.q.shape == (30, 6) and sim.positions.shape == (30, 3)
    assert sim.orientations is None and sim.markers is None
    # Without noise a measurement is where the twin takes its marker.
    reached = sim.twin.reached(sim.q)
    np.testing.assert_allclose(sim.positions, reached[:, :3, 3], atol=1e-12)
    # With noise, the measurement scatters around it by about noise_mm.
    noisy = gpcal.simulate(robot, poses=30, seed=2, errors="geometric,gear", noise_mm=0.01)
    spread = (noisy.positions - noisy.twin.reached(noisy.q)[:, :3, 3]).std()
    assert 0.005e-3 < spread < 0.02e-3, spread
    # Same seed, same twin; another seed, another twin.
    again = gpcal.simulate(robot, poses=30, seed=2, errors="geometric,gear", noise_mm=0.0)
    np.testing.assert_array_equal(again.positions, sim.positions)
    other = gpcal.simulate(robot, poses=30, seed=3, errors="geometric,gear", noise_mm=0.0)
    assert other.twin.truth() != sim.twin.truth()


def test_a_twin_round_trips_through_its_truth_and_pickle(tmp_path):
    twin = gpcal.Twin(gpcal.Robot("kr5"), errors="all", seed=4)
    q, temperatures = twin.sample(10, seed=4)
    for copy in (gpcal.Twin.from_truth(twin.truth()), pickle.loads(pickle.dumps(twin))):
        np.testing.assert_array_equal(copy.reached(q, temperature=25.0), twin.reached(q, temperature=25.0))
    path = tmp_path / "truth.toml"
    twin.save_truth(path)
    assert gpcal.Twin.load(path).truth() == twin.truth()
    # Thermal errors: the arm grows as it warms.
    assert temperatures[-1] > temperatures[0] + 3
    assert not np.allclose(twin.reached(q, temperature=30.0), twin.reached(q, temperature=20.0))


def test_a_calibration_on_a_twin_is_scored_end_to_end():
    robot = gpcal.Robot("puma560")
    sim = gpcal.simulate(robot, poses=120, seed=5, errors="geometric")
    result = gpcal.calibrate(robot, **sim.calibration_arrays(), methods="nominal,parametric")
    # Command the calibrated model at new marker targets; run the hidden arm there.
    q_new, _ = sim.twin.sample(40, seed=99)
    targets = sim.twin.reached(q_new)
    commands, reached, _ = result.model.apply(targets, frame="measurement", point="marker")
    assert reached.all()
    landed = sim.twin.reached(commands)
    error = np.linalg.norm(landed[:, :3, 3] - targets[:, :3, 3], axis=1)
    nominal = gpcal.calibrate(robot, **sim.calibration_arrays(), methods="nominal").model
    commands, _, _ = nominal.apply(targets, frame="measurement", point="marker")
    before = np.linalg.norm(sim.twin.reached(commands)[:, :3, 3] - targets[:, :3, 3], axis=1)
    assert error.mean() < 0.1e-3 < before.mean(), (error.mean(), before.mean())


def test_several_markers_are_measured_and_reached_by_name():
    twin = gpcal.Twin(gpcal.Robot("ur10"), markers={"a": (0, 0, 100), "b": (80, 0, 60)}, noise_mm=0)
    assert twin.markers == ["a", "b"]
    q, t = twin.sample(5)
    sim = twin.measure(q, t)
    assert len(sim) == 10 and sim.markers == ["a", "b"] * 5
    np.testing.assert_allclose(sim.positions[1::2], twin.reached(q, marker="b")[:, :3, 3], atol=1e-12)
    with pytest.raises(ValueError, match="marker `c`: the twin's markers are a, b"):
        twin.reached(q, marker="c")


@pytest.mark.parametrize(
    "options, message",
    [
        (dict(noise_mm=-1), r"noise_mm: must be a number from 0 to 100, got -1"),
        (dict(gear_deg=float("nan")), r"gear_deg: must be a number"),
        (dict(markers={"a": (0, 0, 1)}), r"markers: give two or more"),
        (dict(marker_mm=(0, 0, 1e9)), r"marker_mm: marker coordinates are mm within"),
        (dict(errors="heat"), r"heat"),
        (dict(speed=3), r"speed: not a twin setting"),
        (dict(compliance_spread=0.5), r"compliance_spread: is a factor of 1 or more, got 0.5"),
        (dict(gear_max_order=0), r"gear_max_order: must be 1 to 64, got 0"),
    ],
)
def test_bad_twin_settings_are_named(options, message):
    with pytest.raises(ValueError, match=message):
        gpcal.Twin(gpcal.Robot("ur10"), **options)


def test_none_means_the_default():
    robot = gpcal.Robot("ur10")
    assert gpcal.Twin(robot, markers=None, gear_max_order=None).truth() == gpcal.Twin(robot).truth()


def test_bad_joints_are_named():
    twin = gpcal.Twin(gpcal.Robot("ur10"))
    with pytest.raises(ValueError, match=r"q must be \(N, 6\)"):
        twin.reached(np.zeros((3, 5)))
    with pytest.raises(ValueError, match=r"q\[1, 2\] is NaN, not a finite number"):
        twin.measure(np.array([[0.0] * 6, [0, 0, np.nan, 0, 0, 0]]))


def test_a_model_reregistered_in_a_moved_setup_commands_as_before():
    robot = gpcal.Robot("puma560")
    sim = gpcal.simulate(robot, poses=150, seed=7, errors="geometric,gear")
    model = gpcal.calibrate(robot, **sim.calibration_arrays(), methods="parametric").model
    # The device moved: turned about z and shifted.
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    shift = np.array([1.0, -2.0, 0.5])
    q_new, _ = sim.twin.sample(60, seed=70)
    seen = sim.twin.measure(q_new, seed=70)
    moved = model.reregistered(seen.q, seen.positions @ turn.T + shift, std=seen.std)
    # The same physical targets, in the moved device's frame: the same commands.
    q_test, _ = sim.twin.sample(30, seed=71)
    targets = sim.twin.reached(q_test)
    there = targets.copy()
    there[:, :3, :3] = turn @ targets[:, :3, :3]
    there[:, :3, 3] = targets[:, :3, 3] @ turn.T + shift
    before, ok_before, _ = model.apply(targets, frame="measurement", point="marker")
    after, ok_after, _ = moved.apply(there, frame="measurement", point="marker")
    # (A target beyond the model's reach is so in either frame.)
    np.testing.assert_array_equal(ok_after, ok_before)
    assert ok_before.sum() >= 25
    # Run the hidden arm at both: the moved model's commands land as well.
    miss = lambda q: np.linalg.norm(
        sim.twin.reached(q[ok_before])[:, :3, 3] - targets[ok_before][:, :3, 3], axis=1).mean()
    assert miss(after) < 1.2 * miss(before) + 5e-6, (miss(before), miss(after))
    assert moved.parameters == model.parameters
    with pytest.raises(ValueError, match="positions"):
        model.reregistered(seen.q, seen.positions[:, :2])
