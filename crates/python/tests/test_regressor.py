"""gpcal.SymbolicRegressor as a scikit-learn user runs it."""

import pickle

import numpy as np
import pytest

import gpcal
from gpcal import _native


def koza1(n=200, seed=0, dtype=np.float64):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, size=(n, 1)).astype(dtype)
    y = (x[:, 0] ** 4 + x[:, 0] ** 3 + x[:, 0] ** 2 + x[:, 0]).astype(dtype)
    return x, y


def small(**kw):
    return gpcal.SymbolicRegressor(population_size=200, generations=10, **kw)


def test_defaults_are_the_librarys():
    params = gpcal.SymbolicRegressor().get_params()
    # Besides the engine's settings: how a fit reports its progress.
    assert params.pop("verbose") is False and params.pop("callback") is None
    assert params.pop("warm_start") is False
    assert params == dict(_native.default_settings())


def test_progress_reaches_a_callback_and_the_log(caplog):
    import logging

    x, y = koza1()
    seen = []
    small(callback=lambda g, best, evaluations: seen.append((g, best, evaluations))).fit(x, y)
    assert [g for g, _, _ in seen] == list(range(11))
    assert all(b >= a for (_, a, _), (_, b, _) in zip(seen[1:], seen)), "keep-best never gets worse"
    with caplog.at_level(logging.INFO, logger="gpcal"):
        small(verbose=True).fit(x, y)
    assert sum("generation" in r.message for r in caplog.records) == 11

    def stop(generation, best, evaluations):
        if generation == 3:
            raise RuntimeError("enough")

    with pytest.raises(ValueError, match="the callback raised RuntimeError: enough"):
        small(callback=stop).fit(x, y)


def test_fits_koza1_and_every_front_formula_predicts_as_printed():
    x, y = koza1()
    model = small(select="accuracy").fit(x, y)
    assert model.score(x, y) > 0.99
    assert model.pareto_front_, "a front"
    for i, member in enumerate(model.pareto_front_):
        predicted = model.predict(x, member=i)
        mse = float(np.mean((predicted - y) ** 2))
        assert mse == pytest.approx(member["mse_train"], rel=1e-9, abs=1e-15)
    # The model is the chosen member, and predicts what its formula says.
    chosen = model.pareto_front_[model.chosen_]
    assert model.model_ == chosen["formula"]
    np.testing.assert_allclose(model.predict(x), model.predict(x, member=model.chosen_), rtol=1e-12, atol=1e-12)
    assert len(model.history_) == model.n_generations_ + 1
    assert 0 < model.engine_seconds_


def test_same_seed_same_model_on_any_thread_count():
    x, y = koza1()
    one = small(random_state=7, n_threads=1).fit(x, y)
    two = small(random_state=7, n_threads=2).fit(x, y)
    assert one.model_json_ == two.model_json_
    other = small(random_state=8, n_threads=2).fit(x, y)
    assert other.model_json_ != one.model_json_


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("order", ["C", "F"])
def test_dtypes_and_layouts_give_the_same_model(dtype, order):
    x, y = koza1()
    reference = small().fit(x, y)
    again = small().fit(np.asarray(x, dtype=dtype, order=order), np.asarray(y, dtype=dtype))
    if dtype == np.float64:
        assert again.model_json_ == reference.model_json_
    else:
        assert again.score(x, y) > 0.99


def test_f32_precision_fits():
    x, y = koza1()
    assert small(precision="f32").fit(x, y).score(x, y) > 0.99


def test_bad_input_is_a_value_error_naming_where():
    x, y = koza1(20)
    x[3, 0] = np.nan
    with pytest.raises(ValueError, match="contains NaN at row 3, column 0"):
        small().fit(x, y)
    x, y = koza1(20)
    y[5] = np.inf
    with pytest.raises(ValueError, match="contains inf at row 5"):
        small().fit(x, y)
    with pytest.raises(ValueError, match="functions"):
        small(functions="add,frobnicate").fit(*koza1(20))
    with pytest.raises(ValueError, match="select"):
        small(select="shortest").fit(*koza1(20))
    # Time limits a clock cannot count are refused, not a panic.
    for limit, message in [(-1.0, "above 0"), (float("nan"), "above 0"), (1e300, "clock can count")]:
        with pytest.raises(ValueError, match=f"time_limit: .*{message}"):
            small(time_limit=limit).fit(*koza1(20))
    with pytest.raises(ValueError, match="constant"):
        small().fit(np.arange(20.0).reshape(-1, 1), np.ones(20))
    with pytest.raises(ValueError, match="inconsistent numbers of samples"):
        small().fit(np.ones((5, 1)), np.ones(4))
    fitted = small().fit(*koza1(20))
    with pytest.raises(ValueError, match="features"):
        fitted.predict(np.ones((3, 2)))


def test_pickle_round_trips():
    x, y = koza1()
    model = small().fit(x, y)
    back = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(back.predict(x), model.predict(x))
    assert back.get_params() == model.get_params()


def test_pandas_column_names_become_variable_names():
    pd = pytest.importorskip("pandas")
    x, y = koza1()
    frame = pd.DataFrame({"speed": x[:, 0]})
    model = small().fit(frame, y)
    assert "speed" in model.model_
    assert list(model.feature_names_in_) == ["speed"]


def test_sympy_gives_the_formula():
    sympy = pytest.importorskip("sympy")
    x, y = koza1()
    model = small().fit(x, y)
    expression = model.sympy()
    f = sympy.lambdify(sympy.Symbol("x0"), expression, "numpy")
    np.testing.assert_allclose(f(x[:, 0]), model.predict(x), rtol=1e-9, atol=1e-9)


def test_clone_and_set_params():
    from sklearn.base import clone

    model = small(random_state=3)
    copy = clone(model)
    assert copy.get_params() == model.get_params()
    copy.set_params(generations=2)
    assert copy.generations == 2 and model.generations == 10


def gpcal_binary():
    """The CLI built beside this package (`cargo test` builds target/debug/gpcal)."""
    import os
    import pathlib

    if os.environ.get("GPCAL_BIN"):
        return pathlib.Path(os.environ["GPCAL_BIN"])
    root = pathlib.Path(__file__).resolve().parents[3]
    for profile in ("debug", "release"):
        candidate = root / "target" / profile / "gpcal"
        if candidate.exists():
            return candidate
    return None


def test_the_model_is_the_file_the_cli_writes(tmp_path):
    import subprocess

    binary = gpcal_binary()
    if binary is None:
        pytest.skip("no gpcal binary (build it with `cargo build -p gpcal-cli` or set GPCAL_BIN)")
    x, y = koza1()
    data = tmp_path / "koza1.csv"
    data.write_text("x0,y\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(x[:, 0], y)))
    out = tmp_path / "model.json"
    subprocess.run(
        [str(binary), "regress", "--data", str(data), "--target", "y", "--population", "200",
         "--generations", "10", "--seed", "4", "--quiet", "-o", str(out)],
        check=True,
    )
    model = small(random_state=4).fit(x, y)
    assert out.read_text() == model.model_json_


def test_passes_scikit_learns_estimator_checks():
    from sklearn.utils.estimator_checks import check_estimator

    results = check_estimator(gpcal.SymbolicRegressor(population_size=50, generations=3), on_fail=None)
    failed = [(r["check_name"], str(r["exception"])) for r in results if r["status"] == "failed"]
    assert not failed, failed
    skipped = {r["check_name"] for r in results if r["status"] == "skipped"}
    # check_array_api_input runs only with SCIPY_ARRAY_API=1 and an array-API
    # library installed; gpcal reads NumPy arrays (anything np.asarray takes).
    assert skipped <= {"check_array_api_input"}, skipped


class _working_directory:
    def __init__(self, path):
        self.path = path

    def __enter__(self):
        import os

        self.before = os.getcwd()
        os.chdir(self.path)

    def __exit__(self, *_):
        import os

        os.chdir(self.before)


def test_the_readme_quick_starts_run_as_written():
    import pathlib
    import re

    here = pathlib.Path(__file__).resolve().parent
    for readme in (here.parents[2] / "README.md", here.parent / "README.md"):
        blocks = re.findall(r"```python\n(.*?)```", readme.read_text(), re.S)
        assert blocks, f"{readme} has a Python quick start"
        for block in blocks:
            # Quick starts name files relative to the repository's root.
            with _working_directory(here.parents[2]):
                exec(compile(block, str(readme), "exec"), {})


def test_works_without_scikit_learn():
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['sklearn'] = None\n"
        "import numpy as np, gpcal\n"
        "x = np.linspace(-1, 1, 50).reshape(-1, 1); y = x[:, 0] ** 2\n"
        "m = gpcal.SymbolicRegressor(population_size=100, generations=5).fit(x, y)\n"
        "assert m.score(x, y) > 0.99, m.score(x, y)\n"
        "assert m.set_params(generations=2).get_params()['generations'] == 2\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "ok", out.stderr


def interrupted_run(code, after_s):
    """Run `code` in a fresh Python, Ctrl-C it `after_s` seconds after it
    prints `start`, and return its standard output (it must exit cleanly)."""
    import signal
    import subprocess
    import sys
    import time

    # Python leaves Ctrl-C ignored when it starts with SIGINT ignored, as
    # every command of a background job in a shell does: give the child the
    # terminal's default, whatever this process inherited.
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert proc.stdout.readline().strip() == "start"
    time.sleep(after_s)
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        # Show where it stood: a lost interrupt and a stuck worker look alike from here.
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"still running 120 s after Ctrl-C; stdout {out!r}, stderr {err[-2000:]!r}")
    assert proc.returncode == 0, err
    return out


def test_ctrl_c_ends_the_fit_with_the_best_so_far():
    code = (
        "import warnings, numpy as np, gpcal\n"
        "x = np.linspace(-1, 1, 2000).reshape(-1, 1); y = x[:, 0] ** 3 + x[:, 0]\n"
        "print('start', flush=True)\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        "    m = gpcal.SymbolicRegressor(population_size=500, generations=100000).fit(x, y)\n"
        "print('generations', m.n_generations_, 'warned', len(caught), flush=True)\n"
        "print('r2', m.score(x, y), flush=True)\n"
    )
    words = interrupted_run(code, 2.0).split()
    generations = int(words[words.index("generations") + 1])
    assert 0 < generations < 100000
    assert words[words.index("warned") + 1] == "1"
    assert float(words[words.index("r2") + 1]) > 0.9


def test_warm_start_continues_the_run_to_where_one_run_ends():
    x, y = koza1()
    whole = gpcal.SymbolicRegressor(population_size=200, generations=12).fit(x, y)
    model = gpcal.SymbolicRegressor(population_size=200, generations=5, warm_start=True).fit(x, y)
    model.set_params(generations=12).fit(x, y)
    assert model.model_json_ == whole.model_json_
    assert model.n_generations_ == 12
    back = pickle.loads(pickle.dumps(model))
    back.set_params(generations=15).fit(x, y)
    assert back.n_generations_ == 15
    # Other data is another run: refused, not silently restarted.
    with pytest.raises(ValueError, match="warm start|data"):
        model.set_params(generations=20).fit(x * 2, y)


def test_sample_weight_of_ones_changes_nothing_and_zero_removes_rows():
    x, y = koza1(n=300)
    plain = small(select="accuracy").fit(x, y)
    ones = small(select="accuracy").fit(x, y, sample_weight=np.ones(len(y)))
    assert ones.model_json_ == plain.model_json_
    assert small(select="accuracy").fit(x, y, sample_weight=1.0).model_json_ == plain.model_json_
    # A third of the rows corrupted and weighted zero: the fit follows the rest.
    corrupt = y.copy()
    corrupt[::3] = 50.0
    weights = np.ones(len(y))
    weights[::3] = 0.0
    clean = np.arange(len(y)) % 3 != 0
    weighted = small(select="accuracy").fit(x, corrupt, sample_weight=weights)
    assert weighted.score(x[clean], y[clean]) > 0.99
    assert small(select="accuracy").fit(x, corrupt).score(x[clean], y[clean]) < 0.5
    # The reported training error is the weighted one: the MSE over the rows that count.
    best = min(m["mse_train"] for m in weighted.pareto_front_)
    predicted = weighted.predict(x[clean], member=len(weighted.pareto_front_) - 1)
    assert best == pytest.approx(float(np.mean((predicted - y[clean]) ** 2)), rel=1e-9, abs=1e-15)
    # score() weighs its rows too (scikit-learn's weighted R^2).
    assert weighted.score(x, corrupt, sample_weight=weights) == pytest.approx(weighted.score(x[clean], y[clean]))


@pytest.mark.parametrize(
    "weights, message",
    [
        (lambda n: -np.ones(n), r"sample_weight is -1.0 at row 0"),
        (lambda n: np.r_[np.ones(n - 1), np.nan], rf"sample_weight contains NaN at row"),
        (lambda n: np.ones(n - 1), r"sample_weight has shape \(\d+,\); it must be"),
        (lambda n: np.ones((n, 2)), r"sample_weight has shape"),
        (lambda n: np.zeros(n), r"zero for every row"),
    ],
)
def test_bad_sample_weights_are_refused_by_row(weights, message):
    x, y = koza1(n=50)
    with pytest.raises(ValueError, match=message):
        small().fit(x, y, sample_weight=weights(len(y)))


def test_pruning_drops_what_changes_nothing():
    # With local search an exact fit carries near-zero terms; pruned, the
    # chosen member is shorter and scores the same on the training rows.
    rng = np.random.default_rng(1)
    x = rng.uniform(1, 5, size=(500, 3))
    y = 1.5 * x[:, 0] * x[:, 1] / x[:, 2] + np.sin(x[:, 0])
    settings = dict(functions="add,sub,mul,div,sin", local_search_iterations=10, random_state=3)
    kept = small(prune=False, **settings).fit(x, y)
    pruned = small(**settings).fit(x, y)
    assert pruned.get_params()["prune"] is True
    length = lambda m: m.pareto_front_[m.chosen_]["length"]
    assert length(pruned) < length(kept)
    assert pruned.score(x, y) >= kept.score(x, y) - 1e-12
    with pytest.raises(ValueError, match="prune"):
        small(prune="yes").fit(x, y)
