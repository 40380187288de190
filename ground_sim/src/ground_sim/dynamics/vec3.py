"""3-vector helpers for the per-cycle code paths (numpy's np.cross costs ~30 µs on two 3-vectors)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Arr = NDArray[np.float64]


def cross(a: Arr, b: Arr) -> Arr:
    """a × b for two 3-vectors."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
