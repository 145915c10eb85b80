"""gpcal for Python: symbolic regression on gpcal's bytecode GP engine.

    from gpcal import SymbolicRegressor
    model = SymbolicRegressor(generations=20, random_state=1).fit(X, y)
    model.model_, model.pareto_front_, model.predict(X)
"""

from ._calibration import CalibrationModel, CalibrationResult, calibrate, load_model
from ._native import Robot, __version__
from ._regressor import SymbolicRegressor

__all__ = [
    "CalibrationModel",
    "CalibrationResult",
    "Robot",
    "SymbolicRegressor",
    "__version__",
    "calibrate",
    "load_model",
]
