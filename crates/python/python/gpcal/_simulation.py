"""`gpcal.Twin` and `gpcal.simulate`: deliberately imperfect twins of a
robot, the bench a calibration is tried on before a real cell.

`simulate(robot, poses=250, seed=3, errors="all")` measures what
`gpcal simulate --robot ... --poses 250 --seed 3 --errors all` measures
(the same CSV bytes, the same truth file); the result's arrays go straight
into `gpcal.calibrate`, and `twin.reached(q)` runs the hidden arm at the
commands a calibrated model gives, to score it end to end.
"""

import numpy as np

from . import _native


class Twin:
    """A twin of `robot` with hidden errors drawn from keyword settings
    (the library's defaults, those of `gpcal simulate`'s flags):
    errors ("geometric", "compliance", "gear", "thermal", "backlash", comma-separated,
    "all" or "none"), noise_mm, noise_deg, orientation (measure it too),
    length_sigma_mm, angle_sigma_deg, compliance_mrad, compliance_spread
    (each joint's stiffness off by a random factor up to this), gear_deg,
    gear_max_order (harmonics of random orders up to this), backlash_deg
    (the largest whole gear play; gravity takes it up), payload_kg, marker_mm (x, y, z on the flange), markers (a dict of
    name -> (x, y, z) mm: every pose is measured with each) and seed."""

    def __init__(self, robot, **options):
        # A keyword given as None means its default.
        options = {k: v for k, v in options.items() if v is not None}
        if "markers" in options:
            options["markers"] = [(str(n), tuple(float(v) for v in xyz))
                                  for n, xyz in dict(options["markers"]).items()]
        if "marker_mm" in options:
            options["marker_mm"] = tuple(float(v) for v in options["marker_mm"])
        self._native = _native.Twin(robot, options or None)

    @classmethod
    def from_truth(cls, text):
        """The twin a truth file's text describes (`gpcal simulate --save-truth`)."""
        twin = cls.__new__(cls)
        twin._native = _native.Twin.from_truth(text)
        return twin

    @classmethod
    def load(cls, path):
        """The twin of a truth file."""
        with open(path) as f:
            twin = cls.__new__(cls)
            twin._native = _native.Twin.from_truth(f.read(), str(path))
            return twin

    @property
    def nominal(self):
        """The nominal robot (a `gpcal.Robot`): what calibration starts from."""
        return self._native.nominal

    @property
    def markers(self):
        """The markers' names (empty for one unnamed marker)."""
        return self._native.markers

    def truth(self):
        """The hidden errors as the truth file's TOML text."""
        return self._native.truth_toml()

    def save_truth(self, path):
        with open(path, "w") as f:
            f.write(self._native.truth_toml())

    def sample(self, n, seed=1):
        """`n` random commanded joint vectors (N x dof) and their temperatures
        (deg C), as `gpcal simulate --poses n --seed seed` draws them."""
        return self._native.sample(int(n), int(seed))

    def measure(self, q, temperatures=None, seed=1):
        """A `Simulation`: the twin measured at commanded `q` (N x dof) and
        `temperatures` (N, deg C; 20 without), with the tracker's noise."""
        q = np.ascontiguousarray(q, dtype=np.float64)
        if q.ndim != 2:
            raise ValueError(f"q must be (N, dof), got shape {q.shape}")
        if temperatures is None:
            temperatures = np.full(q.shape[0], 20.0)
        temperatures = np.ascontiguousarray(temperatures, dtype=np.float64).reshape(-1)
        return Simulation(self, self._native.measure(q, temperatures, int(seed)))

    def reached(self, q, point="marker", marker=None, temperature=20.0):
        """Where the twin really takes a marker (or with point="tool" its tool)
        when commanded `q`: noise-free poses (N x 4 x 4, or 4 x 4 for one
        joint vector) in the measurement frame."""
        q = np.ascontiguousarray(q, dtype=np.float64)
        single = q.ndim == 1
        poses = self._native.reached(q.reshape(1, -1) if single else q, point, marker,
                                     float(temperature))
        return poses[0] if single else poses

    def __reduce__(self):
        return (Twin.from_truth, (self.truth(),))


class Simulation:
    """Measurements of a twin, one row per pose and marker: `q` (N x dof),
    `positions` (N x 3, m, the device's frame), `orientations` (N x 3 x 3
    or None), `std` (N x 3, m), `markers` (N names, or None for one marker),
    `temperatures` (N, deg C), and the `twin` measured."""

    def __init__(self, twin, arrays):
        self.twin = twin
        self.q = arrays["q"]
        self.positions = arrays["positions"]
        self.orientations = arrays["orientations"]
        self.std = arrays["std"]
        self.markers = arrays["markers"]
        self.temperatures = arrays["temperatures"]
        self._csv = arrays["csv"]

    def __len__(self):
        return self.q.shape[0]

    def to_csv(self):
        """The measurement CSV's text, as `gpcal simulate -o` writes it."""
        return self._csv

    def save(self, path):
        with open(path, "w") as f:
            f.write(self._csv)

    def calibration_arrays(self):
        """The keyword arguments `gpcal.calibrate(robot, **...)` takes."""
        return dict(q=self.q, positions=self.positions, orientations=self.orientations,
                    std=self.std, markers=self.markers)


def simulate(robot, poses=100, q=None, seed=1, **options):
    """Draw a twin of `robot` (`Twin`'s keyword settings) and measure it at
    `poses` random joint vectors, or at the commanded joints `q` (N x dof),
    with `seed` for the twin, the poses and the noise, as `gpcal simulate`
    does. Returns a `Simulation` (its `twin` holds the hidden errors)."""
    twin = Twin(robot, seed=seed, **options)
    if q is None:
        q, temperatures = twin.sample(poses, seed)
    else:
        q = np.ascontiguousarray(q, dtype=np.float64)
        temperatures = twin._native.temperatures(q.shape[0], int(seed))
    return twin.measure(q, temperatures, seed)
