"""js10_env._libm: the C library's transcendental functions of arrays, to the bit, on both of its
paths (a list through :mod:`math` for small arrays, a compiled loop for large finite ones)."""

import math

import numpy as np
import pytest

from js10_env import _libm
from js10_env.control.kernels import HAVE_NUMBA


def _math_of(function, x: np.ndarray) -> np.ndarray:  # noqa: ANN001
    """The expectation: Python's math function of each element, one by one."""
    return np.array([function(float(v)) for v in x.reshape(-1)]).reshape(x.shape)


def _samples(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    parts = [
        rng.uniform(-7.0, 7.0, 3000),  # a reference table's phases
        rng.uniform(-1e4, 1e4, 1000),
        rng.standard_normal(500) * 1e15,  # the argument reduction of large values
        rng.standard_normal(200) * 1e-300,  # tiny and subnormal
        np.array([0.0, -0.0, math.pi, -math.pi / 2, 1e300, -1e300, 5e-324]),
    ]
    return np.concatenate(parts)


@pytest.mark.parametrize("name", ["cos", "sin", "exp", "log1p"])
@pytest.mark.parametrize("shape", [(5,), (63,), (64,), (4707,), (3, 1569)])
def test_array_functions_equal_math_to_the_bit(name: str, shape: tuple[int, ...]) -> None:
    function = getattr(math, name)
    x = _samples(len(shape) + shape[-1])[: math.prod(shape)].reshape(shape)
    if name == "exp":
        x = np.clip(x, -700.0, 700.0)
    if name == "log1p":
        x = np.abs(x)
    got = getattr(_libm, name)(x)
    assert got.shape == x.shape and got.dtype == np.float64
    np.testing.assert_array_equal(got.view(np.int64), _math_of(function, x).view(np.int64))


@pytest.mark.skipif(not HAVE_NUMBA, reason="the compiled path needs numba")
def test_large_finite_cos_and_sin_take_the_compiled_loop_and_small_or_infinite_ones_do_not(monkeypatch) -> None:  # noqa: ANN001
    calls: list[int] = []
    kernels = dict(_libm._ARRAY_KERNELS)
    for function, kernel in kernels.items():
        monkeypatch.setitem(_libm._ARRAY_KERNELS, function, lambda x, out, k=kernel: (calls.append(x.size), k(x, out)))
    _libm.cos(np.linspace(0.0, 1.0, _libm.KERNEL_MIN_SIZE))
    _libm.sin(np.linspace(0.0, 1.0, _libm.KERNEL_MIN_SIZE - 1))
    assert calls == [_libm.KERNEL_MIN_SIZE]
    x = np.linspace(0.0, 1.0, 100)
    x[50] = np.inf
    with pytest.raises(ValueError, match="math domain error"):  # as math.cos(inf): the list path
        _libm.cos(x)
    x[50] = np.nan
    assert np.isnan(_libm.sin(x)[50]) and calls == [_libm.KERNEL_MIN_SIZE]
