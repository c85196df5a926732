"""Type aliases shared by every module: arrays of floats and plain-float 3-vectors."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: A numpy array of float64 (shapes are stated where it is used).
Array = NDArray[np.float64]

#: A 3-vector of plain floats, ``(x, y, q)`` in generalized coordinates (the hot paths use tuples, not numpy).
Vec3 = tuple[float, float, float]

#: ``B^-1`` as three rows of plain floats.
WRows = tuple[Vec3, Vec3, Vec3]
