"""Per-call times of the Robotics Toolbox for Python on its DH Puma 560 model,
the same joint vector gpcal's criterion bench uses (benches/kinematics.rs)."""

import timeit

import numpy as np
import roboticstoolbox as rtb

robot = rtb.models.DH.Puma560()
q = np.array([0.3, 0.7, -0.9, 0.4, -1.1, 0.6])
target = robot.fkine(q)


def per_call(f, n):
    return min(timeit.repeat(f, number=n, repeat=3)) / n


print(f"roboticstoolbox {rtb.__version__}, DH Puma 560")
print(f"fkine     {per_call(lambda: robot.fkine(q), 2000) * 1e6:10.1f} us")
print(f"jacob0    {per_call(lambda: robot.jacob0(q), 2000) * 1e6:10.1f} us")
print(f"ikine_a   {per_call(lambda: robot.ikine_a(target), 200) * 1e6:10.1f} us  (closed form, one configuration)")
print(f"ikine_LM  {per_call(lambda: robot.ikine_LM(target, q0=q + 0.01), 100) * 1e6:10.1f} us  (numeric)")
