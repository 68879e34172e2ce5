"""64-byte aligned NumPy buffers.

ProxSuite's Eigen kernels take vectorised or scalar paths depending on the alignment of the
input arrays, so the same QP can give results that differ in the last bits (measured: ~1e-17
in τ between two controllers). Passing buffers with one fixed alignment makes the solve, and
so the whole closed loop, bit-reproducible for a seed.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

ALIGNMENT = 64  # bytes: a cache line, enough for AVX-512


def aligned_zeros(shape: int | tuple[int, ...]) -> NDArray[np.float64]:
    """A C-contiguous float64 array of zeros whose data starts on a 64-byte boundary."""
    shape_t = (shape,) if isinstance(shape, int) else tuple(shape)
    n = int(np.prod(shape_t)) if shape_t else 1
    raw = np.zeros(n + ALIGNMENT // 8, dtype=np.float64)
    offset = (-raw.ctypes.data % ALIGNMENT) // 8
    return raw[offset : offset + n].reshape(shape_t)


def is_aligned(a: np.ndarray) -> bool:
    return a.ctypes.data % ALIGNMENT == 0 and a.flags.c_contiguous
