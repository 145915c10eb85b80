"""gpcal for Python: symbolic regression on gpcal's bytecode GP engine.

    from gpcal import SymbolicRegressor
    model = SymbolicRegressor(generations=20, random_state=1).fit(X, y)
    model.model_, model.pareto_front_, model.predict(X)
"""

from ._calibration import CalibrationModel, CalibrationResult, calibrate, load_model
from ._native import Robot, __version__
from ._regressor import SymbolicRegressor
from ._simulation import Simulation, Twin, simulate

__all__ = [
    "CalibrationModel",
    "CalibrationResult",
    "Robot",
    "Simulation",
    "SymbolicRegressor",
    "Twin",
    "__version__",
    "calibrate",
    "load_model",
    "simulate",
]
