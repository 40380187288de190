"""3-vector helpers for the per-cycle code paths, spelled out element by element.

Why not numpy's ``@`` / ``np.linalg.norm``: on 3-vectors numpy hands them to BLAS, and OpenBLAS picks its
kernel by CPU model at run time (with fused multiply-adds in one order on one x86-64, without them or in
another order on the next), so the last bit of a dot product depended on the machine. These helpers fix the
order (left to right, one rounding per operation) and the compiled kernels spell the same order
(``native/gx_vec.h``, ``ground_sim.kernels``), so they and this reference agree bit for bit on every machine. They are also faster than numpy on
three elements (np.cross costs ~30 µs on two 3-vectors).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

Arr = NDArray[np.float64]


_F64 = np.dtype(np.float64)


def _plain(a: Any) -> Any:
    """A float64 array as nested Python floats (the same doubles, so the same roundings: CPython and
    numpy both do one IEEE operation per ``*``/``+``); anything else as given. Indexing an array element
    by element costs ~0.1 µs per element in numpy scalars, which dominated these 3-element helpers."""
    return a.tolist() if isinstance(a, np.ndarray) and a.dtype == _F64 else a


def cross(a: Arr, b: Arr) -> Arr:
    """a × b for two 3-vectors."""
    a, b = _plain(a), _plain(b)
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def dot(a: Arr, b: Arr) -> float:
    """a · b of two 3-vectors: (a0 b0 + a1 b1) + a2 b2."""
    a, b = _plain(a), _plain(b)
    return float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def norm(a: Arr) -> float:
    """|a| of a 3-vector: sqrt(a · a)."""
    a = _plain(a)
    return math.sqrt(float(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]))


def norm4(q: Arr) -> float:
    """|q| of a 4-vector (a quaternion): sqrt(((q0² + q1²) + q2²) + q3²)."""
    q = _plain(q)
    return math.sqrt(float(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]))


def _elements(m: Arr) -> tuple[float, ...]:
    """The nine elements of a 3x3 matrix, row by row, as plain floats (or as given for other element types)."""
    if isinstance(m, np.ndarray) and m.dtype == _F64:
        (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = m.tolist()
        return m00, m01, m02, m10, m11, m12, m20, m21, m22
    return tuple(m[i, j] for i in range(3) for j in range(3))


def mv(m: Arr, v: Arr) -> Arr:
    """m v of a 3x3 matrix and a 3-vector, each row as ``dot``."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = _elements(m)
    v = _plain(v)
    return np.array([m00 * v[0] + m01 * v[1] + m02 * v[2],
                     m10 * v[0] + m11 * v[1] + m12 * v[2],
                     m20 * v[0] + m21 * v[1] + m22 * v[2]])


def mtv(m: Arr, v: Arr) -> Arr:
    """mᵀ v of a 3x3 matrix and a 3-vector, each column as ``dot``."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = _elements(m)
    v = _plain(v)
    return np.array([m00 * v[0] + m10 * v[1] + m20 * v[2],
                     m01 * v[0] + m11 * v[1] + m21 * v[2],
                     m02 * v[0] + m12 * v[1] + m22 * v[2]])


def inverse3(m: Arr) -> Arr:
    """m⁻¹ of a 3x3 matrix by cofactors over the determinant (LAPACK's getri would pick its kernel by CPU)."""
    c = np.array([[m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1], m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2],
                   m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]],
                  [m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2], m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0],
                   m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]],
                  [m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0], m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1],
                   m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]]])
    det = float(m[0, 0] * c[0, 0] + m[0, 1] * c[1, 0] + m[0, 2] * c[2, 0])
    if det == 0.0 or not math.isfinite(det):
        raise ValueError(f"inverse3: singular matrix {m!r}")
    return c / det
