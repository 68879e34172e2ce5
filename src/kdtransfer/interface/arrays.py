"""Array type aliases used across the package."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]  # a float64 NumPy array (units are stated where it is used)
