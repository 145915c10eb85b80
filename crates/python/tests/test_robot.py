"""gpcal.Robot: kinematics over NumPy arrays, the CLI's numbers to the last bit."""

import pickle
import subprocess

import numpy as np
import pytest

import gpcal
from test_regressor import gpcal_binary


def joints(robot, n=50, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
    return lo + (hi - lo) * rng.uniform(0.1, 0.9, size=(n, robot.dof))


@pytest.mark.parametrize("name", ["puma560", "ur10", "irb140"])
def test_fk_is_the_clis_to_the_last_bit(name, tmp_path):
    binary = gpcal_binary()
    if binary is None:
        pytest.skip("no gpcal binary (build it with `cargo build -p gpcal-cli` or set GPCAL_BIN)")
    robot = gpcal.Robot(name)
    q = joints(robot)
    data = tmp_path / "q.csv"
    header = ",".join(f"q{i + 1}" for i in range(robot.dof))
    data.write_text(header + "\n" + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in q))
    out = subprocess.run([str(binary), "fk", "--robot", name, "--data", str(data)], check=True,
                         capture_output=True, text=True).stdout
    cli = np.array([[float(c) for c in line.split(",")[robot.dof:robot.dof + 3]] for line in out.splitlines()[1:]])
    poses = robot.fk(q)
    assert poses.shape == (len(q), 4, 4)
    np.testing.assert_array_equal(poses[:, :3, 3], cli)
    np.testing.assert_array_equal(robot.fk(q[0]), poses[0])


def test_ik_inverts_fk_and_the_jacobian_is_fks_derivative():
    robot = gpcal.Robot("puma560")
    q = joints(robot, 30, seed=1)
    poses = robot.fk(q)
    solved, reached = robot.ik(poses, near=list(q[0]))
    assert reached.all()
    np.testing.assert_allclose(robot.fk(solved), poses, atol=1e-9)
    q1, ok = robot.ik(poses[3], near=list(q[3]))
    assert ok is True
    np.testing.assert_allclose(robot.fk(q1), poses[3], atol=1e-9)
    assert len(robot.ik_all(poses[3])) >= 2, "a spherical wrist has several configurations"
    # all=True: every solution of every pose, each reaching it.
    assert robot.ik(poses[3], all=True) == robot.ik_all(poses[3])
    every = robot.ik(poses[:4], all=True)
    assert len(every) == 4
    for pose, solutions in zip(poses[:4], every):
        assert len(solutions) >= 2
        for q_i, configuration in solutions:
            assert isinstance(configuration, str)
            np.testing.assert_allclose(robot.fk(np.array(q_i)), pose, atol=1e-9)
    # Linear rows of the Jacobian against central differences of fk.
    j = robot.jacobian(q[5])
    assert j.shape == (6, robot.dof)
    h = 1e-6
    for k in range(robot.dof):
        step = np.zeros(robot.dof)
        step[k] = h
        dp = (robot.fk(q[5] + step)[:3, 3] - robot.fk(q[5] - step)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(j[:3, k], dp, atol=1e-6)
    assert robot.jacobian(q).shape == (len(q), 6, robot.dof)


def test_unreachable_poses_are_masked_and_bad_input_named():
    robot = gpcal.Robot("puma560")
    far = np.eye(4)
    far[:3, 3] = [9.0, 9.0, 9.0]
    poses = np.stack([robot.fk(np.zeros(6) + 0.2), far])
    q, reached = robot.ik(poses)
    assert list(reached) == [True, False] and np.isnan(q[1]).all()
    with pytest.raises(ValueError, match="out of reach"):
        robot.ik(far)
    with pytest.raises(ValueError, match=r"q must be \(6,\) or \(N, 6\)"):
        robot.fk(np.zeros(5))
    with pytest.raises(ValueError, match="not a finite number"):
        robot.fk(np.array([0, 0, np.nan, 0, 0, 0.0]))
    with pytest.raises(ValueError, match="not a rotation"):
        robot.ik(np.ones((4, 4)))
    with pytest.raises(ValueError, match="neither a built-in robot"):
        gpcal.Robot("no-such-robot")


def test_descriptions_round_trip_and_pickle():
    robot = gpcal.Robot("ur10")
    q = joints(robot, 5)
    again = gpcal.Robot.from_toml(robot.to_toml())
    np.testing.assert_array_equal(again.fk(q), robot.fk(q))
    urdf = gpcal.Robot.from_urdf(robot.to_urdf())
    np.testing.assert_allclose(urdf.fk(q), robot.fk(q), atol=1e-12)
    back = pickle.loads(pickle.dumps(robot))
    np.testing.assert_array_equal(back.fk(q), robot.fk(q))
    assert back.name == robot.name and back.dof == 6
    assert "puma560" in gpcal.Robot.builtins()
    assert robot.joint_kinds == ["revolute"] * 6
