"""Bit-for-bit comparison of float arrays, for the tests that hold a compiled kernel to the
numpy path it replaces."""

from __future__ import annotations

import numpy as np


def same_bits(a, b) -> bool:
    """The same shape and the same float64 bits everywhere (NaN equal to the same NaN, -0.0
    not equal to 0.0: what == would not tell)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))
