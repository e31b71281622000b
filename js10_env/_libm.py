"""Transcendental functions of arrays through the C library, element by element.

NumPy dispatches ``np.exp``, ``np.sin``, ``np.cos``, ``np.log1p`` and their kin on arrays to
CPU-specific SIMD code (on Linux with AVX512_SKX, Intel's SVML), which can differ from the C
library in the last bit. The episode path uses these helpers instead, so that the same seed gives
the same episode to the bit on every x86-64 CPU, not only on one CPU model (the compiled kernels
and MuJoCo call the C library already). On a CPU without that dispatch the values equal NumPy's.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

KERNEL_MIN_SIZE = 64
"""From this many elements, cos and sin of a finite array run in a compiled loop
(:func:`~js10_env.control.kernels.cos_into`, ``sin_into``) that calls the same C functions as
:mod:`math`: about 8 times faster than the list for a reset's 5 000-point reference table, the same values."""


def elementwise(function: Callable[[float], float], x: np.ndarray) -> np.ndarray:
    """``function`` (a :mod:`math` function) of every element of ``x``, as a float64 array of ``x``'s shape."""
    a = np.asarray(x, dtype=np.float64)
    kernel = _ARRAY_KERNELS.get(function) if a.size >= KERNEL_MIN_SIZE else None
    if kernel is not None and np.isfinite(a).all():  # math raises on inf; the list below keeps that
        out = np.empty(a.shape)
        kernel(np.ascontiguousarray(a).reshape(-1), out.reshape(-1))
        return out
    if a.ndim == 1:  # the env's per-step case: a list, without the generator and the reshape (a third of the cost)
        return np.array([function(v) for v in a.tolist()], dtype=np.float64)
    return np.array([function(v) for v in a.ravel().tolist()], dtype=np.float64).reshape(a.shape)


def exp(x: np.ndarray) -> np.ndarray:
    """e**x element by element (C library)."""
    return elementwise(math.exp, x)


def cos(x: np.ndarray) -> np.ndarray:
    """cos x element by element (C library)."""
    return elementwise(math.cos, x)


def sin(x: np.ndarray) -> np.ndarray:
    """sin x element by element (C library)."""
    return elementwise(math.sin, x)


def log1p(x: np.ndarray) -> np.ndarray:
    """log(1 + x) element by element (C library)."""
    return elementwise(math.log1p, x)


def _array_kernels() -> dict[Callable[[float], float], Callable[[np.ndarray, np.ndarray], None]]:
    from js10_env.control.kernels import HAVE_NUMBA, cos_into, sin_into

    return {math.cos: cos_into, math.sin: sin_into} if HAVE_NUMBA else {}


_ARRAY_KERNELS = _array_kernels()
