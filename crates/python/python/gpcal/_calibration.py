"""`gpcal.calibrate` and `CalibrationModel`: `gpcal calibrate` on arrays.

The comparison's report and the best model travel as the JSON the CLI
writes (`--report`, `-o`), so `CalibrationModel.save` writes a MODEL.json
that `gpcal evaluate` and `gpcal apply` read, and `load_model` reads theirs.
"""

import json
import os

import numpy as np

from . import _native


class CalibrationModel:
    """A calibrated robot in its cell, with its evolved layer if any."""

    def __init__(self, text):
        self._json = text
        self._model = json.loads(text)

    @property
    def method(self):
        return self._model["method"]

    @property
    def robot(self):
        """The calibrated robot in its own frame, with the description's tool."""
        return _native.Robot.from_toml(self._model["robot"])

    @property
    def parameters(self):
        """Identified deviations: dicts of name, nominal, delta, sigma (m, rad), fixed."""
        return self._model["parameters"]

    def to_json(self):
        return self._json

    def save(self, path):
        """Write the model as MODEL.json (what `gpcal calibrate -o` writes)."""
        with open(path, "w") as f:
            f.write(self._json)

    def apply(self, targets, frame="robot", point="tool", marker=None, near=None, extra=None):
        """Joint commands for targets (4 x 4 or N x 4 x 4 poses, metres) of the
        tool (or a marker) in the robot's (or the device's) frame, with the
        values of any extra inputs the model reads (`extra`: name -> one
        value per target). Returns `(q, reached, why)`: q of shape (N, dof),
        NaN where no command reaches the target, a boolean mask, and per
        target the reason it was not."""
        poses = np.asarray(targets, dtype=np.float64)
        single = poses.ndim == 2
        poses = poses.reshape(-1, 4, 4) if single else poses
        if extra is not None:
            extra = {str(k): [float(v) for v in np.asarray(c).reshape(-1)] for k, c in dict(extra).items()}
        q, reached, why = _native.apply_model(
            self._json, np.ascontiguousarray(poses), frame, point, marker,
            None if near is None else [float(v) for v in near], extra)
        return (q[0], bool(reached[0]), why[0]) if single else (q, reached, why)

    def evaluate(self, q, positions, orientations=None, std=None, markers=None, extra=None):
        """The model scored on measured poses (arrays as for `calibrate`):
        the report `gpcal evaluate --report` writes, as a dict (val_mean_mm,
        val_rms_mm, ..., compensation_mm to first order)."""
        data = _arrays(self.robot, q, positions, orientations, std, markers, extra)
        return json.loads(_native.evaluate_model(self._json, data))

    def reregistered(self, q, positions, orientations=None, std=None, markers=None, extra=None):
        """This model in another setup (the device or the robot moved, the
        marker remounted): the device frame and markers fitted anew on poses
        measured there (arrays as for `calibrate`), everything about the
        robot kept. A marker mounted at another point sees errors the
        calibration could not: calibrate again for that."""
        data = _arrays(self.robot, q, positions, orientations, std, markers, extra)
        return CalibrationModel(_native.reregister_model(self._json, data))

    def __reduce__(self):
        return (CalibrationModel, (self._json,))


def load_model(path):
    """A MODEL.json written by `gpcal calibrate -o` or `CalibrationModel.save`."""
    with open(path) as f:
        return CalibrationModel(f.read())


class CalibrationResult:
    """Every method's scores (`table`, the report's rows), the most accurate
    method's name (`best`) and model (`model`), and the whole report."""

    def __init__(self, report_json, model_json):
        self.report = json.loads(report_json)
        self.table = self.report["methods"]
        self.model = CalibrationModel(model_json)
        self.best = self.model.method

    def __repr__(self):
        rows = ", ".join(f"{m['method']} {m['val_rms_mm']:.4f} mm" for m in self.table)
        return f"CalibrationResult(best={self.best!r}: {rows})"


def _arrays(robot, q, positions, orientations=None, std=None, markers=None, extra=None):
    """One measurement set's arrays, shaped and typed for the library (which
    checks every value as it checks a measurement file)."""
    def array(values, name, shape_tail):
        if values is None:
            return None
        a = np.ascontiguousarray(values, dtype=np.float64)
        if a.ndim != 1 + len(shape_tail) or tuple(a.shape[1:]) != shape_tail:
            raise ValueError(f"{name} must be (N, {', '.join(map(str, shape_tail))}), got {a.shape}")
        return a
    return dict(
        q=array(q, "q", (robot.dof,)),
        positions=array(positions, "positions", (3,)),
        orientations=array(orientations, "orientations", (3, 3)),
        std=array(std, "std", (3,)),
        markers=None if markers is None else [str(m) for m in markers],
        extra=None if extra is None else {str(k): [float(v) for v in np.asarray(c).reshape(-1)]
                                          for k, c in dict(extra).items()},
    )


def _progress(verbose, callback):
    """What hears of a calibration's steps: `callback(event)` with a dict
    (kind "method": method, index, of; kind "generations": search,
    searches, done, total), and with `verbose` the `gpcal` logger."""
    if not verbose:
        return callback
    import logging

    log = logging.getLogger("gpcal")

    def report(event):
        if event["kind"] == "method":
            log.info("method %d/%d: %s", event["index"] + 1, event["of"], event["method"])
        elif event["done"] == event["total"] or event["done"] % max(1, event["total"] // 10) == 0:
            log.info("  search %d/%d: generation %d/%d", event["search"] + 1, event["searches"],
                     event["done"], event["total"])
        if callback is not None:
            callback(event)

    return report


def calibrate(robot, q, positions, orientations=None, std=None, markers=None, extra=None,
              methods="all", holdout=0.3, validate=None, split_seed=1, n_threads=0,
              verbose=False, callback=None, **settings):
    """Calibrate `robot` (a `gpcal.Robot`) on measured poses: commanded
    joints `q` (N x dof), measured marker `positions` (N x 3, m, the
    device's frame), optionally `orientations` (N x 3 x 3), per-axis `std`
    (N x 3, m), `markers` (N names) and `extra` columns the evolved layers
    may read (name -> N values, e.g. temperature_c). Every method of
    `methods` is fitted and scored on the poses of `validate` (a dict of
    the same arrays, a `Simulation`, or a measurement CSV's path: a
    calibration is used away from where it was measured), or else on a
    seeded `holdout` share, as `gpcal calibrate` does. Keyword `settings`
    are the evolved layers' (population_size, generations, max_length,
    random_state, local_search_iterations, local_search_rows, precision
    ("f32" or "f64"), functions, gp_inputs). Progress
    goes to `callback(event)` and, with `verbose`, the `gpcal` logger;
    Ctrl-C ends the searches early with what they have (with a warning)."""
    data = _arrays(robot, q, positions, orientations, std, markers, extra)
    if validate is not None and hasattr(validate, "calibration_arrays"):
        validate = validate.calibration_arrays()
    if isinstance(validate, dict):
        validate = _arrays(robot, **validate)
    elif isinstance(validate, os.PathLike):
        validate = os.fspath(validate)
    report, model, interrupted = _native.calibrate_arrays(
        robot, data, methods, float(holdout), int(split_seed), int(n_threads), settings or None,
        validate, _progress(verbose, callback))
    if interrupted:
        import warnings

        warnings.warn("calibration interrupted (Ctrl-C): the evolved layers stopped early",
                      RuntimeWarning, stacklevel=2)
    return CalibrationResult(report, model)
