"""`SymbolicRegressor`: the engine as a scikit-learn estimator.

Every engine setting is a constructor parameter with the library's default
(the same as `gpcal regress`'s; `_native.default_settings()` is the source).
A fitted estimator keeps only plain data (the model file's JSON, the front's
formulas), so it pickles and the model it holds is the file the CLI writes.
"""

import numpy as np

from . import _native

try:  # scikit-learn is optional: without it the estimator still works.
    from sklearn.base import BaseEstimator, RegressorMixin
    from sklearn.utils.validation import check_is_fitted, validate_data
except ImportError:  # without scikit-learn: the parts of its API the estimator offers
    import inspect

    validate_data, check_is_fitted = None, None

    class BaseEstimator:
        def get_params(self, deep=True):
            names = inspect.signature(type(self).__init__).parameters
            return {n: getattr(self, n) for n in names if n != "self"}

        def set_params(self, **params):
            known = self.get_params()
            for name, value in params.items():
                if name not in known:
                    raise ValueError(f"{name}: not a parameter of {type(self).__name__}")
                setattr(self, name, value)
            return self

    class RegressorMixin:
        def score(self, X, y, sample_weight=None):
            """R^2 of the predictions (weighted by `sample_weight` when given)."""
            y = np.asarray(y, dtype=np.float64)
            w = np.ones_like(y) if sample_weight is None else _weights(sample_weight, y[:, None])
            mean = float((w * y).sum() / w.sum())
            residual = y - self.predict(X)
            return 1.0 - float((w * residual**2).sum()) / float((w * (y - mean) ** 2).sum())


def _check_finite(array, name):
    """A ValueError naming the first cell that is not a finite number."""
    bad = ~np.isfinite(array)
    if bad.any():
        where = tuple(np.argwhere(bad)[0])
        what = "NaN" if np.isnan(array[where]) else "inf"
        place = f"row {where[0]}, column {where[1]}" if array.ndim == 2 else f"row {where[0]}"
        raise ValueError(f"{name} contains {what} at {place}: gpcal fits finite numbers only")


def _weights(sample_weight, X):
    """`sample_weight` as one weight per row of X in X's precision: a number
    weights every row alike; otherwise a 1-D array-like of X's row count
    whose entries are finite and not negative (the engine says so too; this
    names the row before any copy is made)."""
    rows = X.shape[0]
    if np.isscalar(sample_weight):
        weights = np.full(rows, sample_weight, dtype=X.dtype)
    else:
        weights = np.asarray(sample_weight, dtype=X.dtype)
        if weights.ndim != 1 or weights.shape[0] != rows:
            raise ValueError(
                f"sample_weight has shape {weights.shape}; it must be ({rows},), one weight per row of X")
    _check_finite(weights, "sample_weight")
    negative = np.flatnonzero(weights < 0)
    if negative.size:
        raise ValueError(f"sample_weight is {weights[negative[0]]} at row {negative[0]}: weights are not negative")
    if not (weights > 0).any():
        raise ValueError("sample_weight is zero for every row: at least one row must count")
    return weights


def _plain(values, name, dtype, ndim):
    """Input checks without scikit-learn: an array of `ndim` dimensions."""
    array = np.asarray(values, dtype=dtype)
    if array.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-dimensional, got shape {array.shape}")
    return array


class SymbolicRegressor(RegressorMixin, BaseEstimator):
    """Evolve a formula predicting `y` from the columns of `X`.

    After `fit`: `model_` (the chosen formula, scaling folded in),
    `pareto_front_` (a list of dicts: length, mse_train, score, formula; each
    formula predicts as printed), `history_` (best training MSE per
    generation), `n_features_in_`, `feature_names_in_` (for frames with
    column names) and `engine_seconds_` (the engine's share of `fit`).
    """

    def __init__(
        self,
        population_size=1000,
        generations=20,
        max_length=50,
        max_depth=12,
        tournament_size=5,
        functions="add,sub,mul,div",
        crossover_probability=0.9,
        mutation_probability=0.25,
        mutations="subtree,point,hoist,insert,remove,constant",
        linear_scaling=True,
        initial_weights="auto",
        constants="auto",
        init="ptc2",
        init_max_length=20,
        weighted_variables=True,
        local_search_iterations=0,
        local_search_rows=5000,
        random_state=1,
        time_limit=None,
        max_evaluations=None,
        target_fitness=None,
        sample_rows=None,
        replacement="keep-best",
        pole_check="sample",
        select="best",
        prune=True,
        precision="f64",
        n_threads=0,
        verbose=False,
        callback=None,
        warm_start=False,
    ):
        self.population_size = population_size
        self.generations = generations
        self.max_length = max_length
        self.max_depth = max_depth
        self.tournament_size = tournament_size
        self.functions = functions
        self.crossover_probability = crossover_probability
        self.mutation_probability = mutation_probability
        self.mutations = mutations
        self.linear_scaling = linear_scaling
        self.initial_weights = initial_weights
        self.constants = constants
        self.init = init
        self.init_max_length = init_max_length
        self.weighted_variables = weighted_variables
        self.local_search_iterations = local_search_iterations
        self.local_search_rows = local_search_rows
        self.random_state = random_state
        self.time_limit = time_limit
        self.max_evaluations = max_evaluations
        self.target_fitness = target_fitness
        self.sample_rows = sample_rows
        self.replacement = replacement
        self.pole_check = pole_check
        self.select = select
        self.prune = prune
        self.precision = precision
        self.n_threads = n_threads
        self.verbose = verbose
        self.callback = callback
        self.warm_start = warm_start

    def _settings(self):
        names = _native.default_settings().keys()  # verbose and callback are not the engine's
        settings = {name: getattr(self, name) for name in names}
        if settings["random_state"] is None:
            settings["random_state"] = 1
        return settings

    def _validate(self, X, y=None, reset=True):
        """X (and y) as arrays in the fit's precision, checked as scikit-learn
        checks them (shape, sparse, complex, feature count and names), then
        for finite cells, naming the first that is not."""
        dtype = np.float32 if self.precision == "f32" else np.float64
        if y is not None:
            # scikit-learn refuses a non-finite y without saying where: say it first.
            values = np.asarray(y) if hasattr(y, "__len__") else None
            if values is not None and values.ndim == 1 and values.dtype.kind in "iuf":
                _check_finite(values, "y")
        if validate_data is not None:
            if y is None and not reset:
                X = validate_data(self, X, reset=False, dtype=dtype, ensure_all_finite=False)
            else:
                X, y = validate_data(self, X, y, dtype=dtype, y_numeric=True, ensure_all_finite=False)
                y = np.asarray(y, dtype=dtype)
        else:
            X = _plain(X, "X", dtype, 2)
            if y is not None:
                y = _plain(y, "y", dtype, 1)
        _check_finite(X, "X")
        if y is not None:
            _check_finite(y, "y")
        return X, y

    def _progress(self):
        """What hears of each generation: `callback(generation, best, evaluations)`,
        and with `verbose` the `gpcal` logger (INFO), one line per generation."""
        if not self.verbose:
            return self.callback
        import logging

        log = logging.getLogger("gpcal")
        user = self.callback

        def report(generation, best, evaluations):
            log.info("generation %d/%d  best %.6e  %d evaluations", generation, self.generations,
                     best, evaluations)
            if user is not None:
                user(generation, best, evaluations)

        return report

    def fit(self, X, y, sample_weight=None):
        """Evolve a model of y from X's columns. With `sample_weight` (one
        finite, non-negative weight per row, not all zero), every error the
        search minimises counts a row by its weight: weight 0 leaves a row
        out, weight 2 counts it twice."""
        columns = getattr(X, "columns", None)
        X, y = self._validate(X, y)
        if X.shape[0] != y.shape[0]:
            raise ValueError(f"X has {X.shape[0]} rows and y {y.shape[0]}")
        weights = None if sample_weight is None else _weights(sample_weight, X)
        if X.shape[0] < 2:
            raise ValueError(f"n_samples={X.shape[0]}: gpcal needs at least 2 samples to fit")
        if columns is not None:
            names = [str(c) for c in columns]
        else:
            names = [f"x{i}" for i in range(X.shape[1])]
        # warm_start continues the previous fit's run (same data and settings,
        # more generations): it ends where one run of them all would.
        resume = getattr(self, "_state_", None) if self.warm_start else None
        result = _native.fit_regression(X, y, names, "y", self._settings(), self._progress(), resume,
                                        weights)
        self._state_ = result["state"]
        self.n_features_in_ = X.shape[1]
        self._names_ = names
        self.model_json_ = result["model_json"]
        self.model_ = result["formula"]
        self.pareto_front_ = result["front"]
        self.chosen_ = result["chosen"]
        self.history_ = result["history"]
        self.n_generations_ = result["generations"]
        self.n_evaluations_ = result["evaluations"]
        self.engine_seconds_ = result["fit_s"]
        if result["interrupted"]:
            import warnings

            warnings.warn(
                f"fit interrupted (Ctrl-C) after generation {result['generations']}: "
                "the model is the best found so far", RuntimeWarning, stacklevel=2)
        return self

    def _check_fitted(self):
        if check_is_fitted is not None:
            check_is_fitted(self, "model_json_")
        elif not hasattr(self, "model_json_"):
            raise ValueError("this SymbolicRegressor is not fitted yet: call fit first")

    def predict(self, X, member=None):
        """Predictions of the model, or of front member `member` (an index
        into `pareto_front_`, evaluated from its formula as printed)."""
        self._check_fitted()
        X, _ = self._validate(X, reset=False)
        X = np.asarray(X, dtype=np.float64)
        if X.shape[1] != self.n_features_in_:
            raise ValueError(f"X has {X.shape[1]} features; the model was fitted on {self.n_features_in_}")
        if member is None:
            return _native.predict(self.model_json_, X)
        formula = self.pareto_front_[member]["formula"]
        return _native.evaluate_formula(formula, list(self._names_), X)

    def sympy(self, member=None):
        """The model (or a front member) as a SymPy expression."""
        import sympy

        self._check_fitted()
        formula = self.model_ if member is None else self.pareto_front_[member]["formula"]
        names = {name: sympy.Symbol(name) for name in self._names_}
        # The VM's functions SymPy does not have (`/` prints as plain division:
        # protected division differs only where a denominator is near zero).
        names["aq"] = lambda a, b: a / sympy.sqrt(1 + b**2)
        names["square"] = lambda a: a**2
        names["neg"] = lambda a: -a
        return sympy.sympify(formula.replace("^", "**"), locals=names)
