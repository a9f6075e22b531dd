"""The filterpy resampling wrapper: guarded weights, seeding, global state, schemes."""

# These tests read and set numpy's global random state on purpose: they check
# that pfik leaves it alone.
# ruff: noqa: NPY002

from __future__ import annotations

import numpy as np
import pytest
from filterpy.monte_carlo import stratified_resample, systematic_resample
from hypothesis import given
from hypothesis import strategies as st

from pfik.ik.resampling import (
    SCHEMES,
    effective_sample_size,
    resample,
    safe_weights,
)

ALL = sorted(SCHEMES)


def _short_weights(seed: int, n: int = 25, total: float = 0.999) -> np.ndarray:
    w = np.random.default_rng(seed).random(n)
    return w / w.sum() * total


# -- the guard -------------------------------------------------------------------


def test_raw_filterpy_indexes_past_the_end_and_the_wrapper_does_not():
    # Weights summing a little below 1 (rounding) make filterpy's
    # systematic and stratified schemes raise IndexError for some seeds.
    failures = 0
    saved = np.random.get_state()
    try:
        for seed in range(200):
            w = _short_weights(seed)
            np.random.seed(seed)
            try:
                systematic_resample(w)
                stratified_resample(w)
            except IndexError:
                failures += 1
    finally:
        np.random.set_state(saved)
    assert failures > 0, "the pitfall this guard exists for did not show up"
    for seed in range(200):
        w = _short_weights(seed)
        for scheme in ("systematic", "stratified"):
            idx = resample(w, scheme, rng=seed)
            assert idx.shape == (25,) and idx.min() >= 0 and idx.max() < 25


def test_safe_weights_normalises_and_ends_above_one():
    w = safe_weights([2.0, 0.0, 6.0, 0.0])
    np.testing.assert_allclose(w, [0.25, 0.0, 0.75, 0.0], atol=1e-11)
    assert np.cumsum(w)[-1] > 1.0
    assert w[1] == 0.0 and w[3] == 0.0  # the margin went to a positive weight


@pytest.mark.parametrize(
    ("weights", "message"),
    [
        ([0.0, 0.0, 0.0], "weights: every one of the 3 weights is zero; at least one must be positive"),
        ([0.5, np.nan, 0.5], "weights: expected finite weights, got nan at index 1"),
        ([0.5, np.inf], "weights: expected finite weights, got inf at index 1"),
        ([0.5, -0.1, 0.6], "weights: expected weights >= 0, got -0.1 at index 1"),
        ([[0.5, 0.5]], "weights: expected shape (N,) with N >= 1, got shape (1, 2)"),
        ([], "weights: expected shape (N,) with N >= 1, got shape (0,)"),
    ],
)
def test_bad_weights_are_rejected_with_the_argument_named(weights, message):
    with pytest.raises(ValueError) as err:
        resample(weights, "systematic", rng=0)
    assert str(err.value) == message


def test_unknown_scheme_is_named():
    with pytest.raises(ValueError) as err:
        resample([0.5, 0.5], "roulette", rng=0)
    assert str(err.value) == (
        "resampling: expected one of ['multinomial', 'residual', 'stratified', 'systematic'], "
        "got 'roulette'"
    )


# -- seeding and the global state -------------------------------------------------


@pytest.mark.parametrize("scheme", ALL)
def test_same_seed_same_indexes_and_global_state_untouched(scheme):
    w = np.random.default_rng(3).random(30)
    np.random.seed(12345)
    before = np.random.get_state()
    a = resample(w, scheme, rng=7)
    b = resample(w, scheme, rng=np.random.default_rng(7))
    after = np.random.get_state()
    np.testing.assert_array_equal(a, b)
    assert before[0] == after[0] and np.array_equal(before[1], after[1]) and before[2:] == after[2:]
    # and the global stream continues exactly where it was
    assert np.random.random() == np.random.RandomState(12345).random_sample()


def test_global_state_restored_when_filterpy_raises(monkeypatch):
    class Boom(Exception):
        pass

    def boom(weights):
        np.random.random()  # draws, then fails
        raise Boom

    monkeypatch.setitem(SCHEMES, "systematic", boom)
    np.random.seed(99)
    before = np.random.get_state()
    with pytest.raises(Boom):
        resample([0.2, 0.8], "systematic", rng=0)
    after = np.random.get_state()
    assert np.array_equal(before[1], after[1]) and before[2] == after[2]


def test_threads_resampling_at_once_get_what_each_gets_alone():
    """The global state is borrowed under a lock for one call only: no interleaving."""
    from concurrent.futures import ThreadPoolExecutor

    weights = [np.random.default_rng(s).random(50) for s in range(40)]
    alone = [resample(w, "stratified", rng=s) for s, w in enumerate(weights)]

    def run(s: int) -> np.ndarray:
        return resample(weights[s], "stratified", rng=s)

    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(run, range(40)))
    for a, b in zip(alone, together):
        np.testing.assert_array_equal(a, b)


# -- what the schemes select -----------------------------------------------------


@given(
    st.lists(st.sampled_from([0.0, 0.0, 1e-9, 0.1, 0.5, 1.0, 3.0]), min_size=1, max_size=40),
    st.integers(0, 2**32 - 1),
    st.sampled_from(ALL),
)
def test_zero_weight_particles_are_never_chosen(raw, seed, scheme):
    w = np.array(raw)
    if not w.any():
        w[0] = 1.0
    idx = resample(w, scheme, rng=seed)
    assert idx.shape == w.shape
    assert np.all(w[idx] > 0)


def test_systematic_copies_are_floor_or_ceil_of_n_w():
    # A known property of systematic resampling: particle i gets floor(N w_i)
    # or ceil(N w_i) copies.
    rng = np.random.default_rng(5)
    for seed in range(50):
        w = rng.random(17)
        w /= w.sum()
        counts = np.bincount(resample(w, "systematic", rng=seed), minlength=17)
        assert np.all(counts >= np.floor(17 * w) - 1e-9)
        assert np.all(counts <= np.ceil(17 * w) + 1e-9)


def test_residual_keeps_the_deterministic_copies():
    w = np.array([0.45, 0.3, 0.15, 0.1])
    for seed in range(30):
        counts = np.bincount(resample(w, "residual", rng=seed), minlength=4)
        assert np.all(counts >= np.floor(4 * w))
        assert counts.sum() == 4


@pytest.mark.parametrize("scheme", ["systematic", "stratified", "multinomial"])
def test_unbiased_schemes_copy_in_proportion_to_weight(scheme):
    w = np.array([0.5, 0.3, 0.15, 0.05])
    counts = np.zeros(4)
    for seed in range(2000):
        counts += np.bincount(resample(w, scheme, rng=seed), minlength=4)
    np.testing.assert_allclose(counts / counts.sum(), w, atol=0.01)


def test_effective_sample_size_known_values():
    assert effective_sample_size([1, 1, 1, 1]) == pytest.approx(4.0)
    assert effective_sample_size([1, 0, 0]) == pytest.approx(1.0)
    assert effective_sample_size([0.5, 0.5, 0.0, 0.0]) == pytest.approx(2.0)
    assert effective_sample_size([0, 0]) == 0.0


def test_schemes_are_named_without_importing_filterpy() -> None:
    """The CLI's parser lists the schemes; filterpy (and scipy.stats) load on the first resample."""
    import subprocess
    import sys

    code = (
        "import sys; from pfik.cli import build_parser; build_parser();"
        "from pfik.ik.resampling import SCHEMES, check_scheme;"
        "assert sorted(SCHEMES) == ['multinomial', 'residual', 'stratified', 'systematic'];"
        "check_scheme('residual'); print('filterpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    assert "systematic" in SCHEMES and len(SCHEMES) == 4
