"""The one quaternion module of ground_sim (seed notes G1, design brief §7).

Convention, shared with the flight code:

* scalar-first Hamilton quaternions ``q = [eta, xi_x, xi_y, xi_z]``;
* passive: ``q_x/y`` describes frame X relative to frame Y, and
  ``v_Y = q_x/y ⊗ v_X ⊗ q_x/y*``, so ``dcm(q_x/y)`` (= [B20]'s R_cl matrix)
  maps Y components to X components: ``v_X = dcm(q_x/y) @ v_Y``;
* composition ``q_x/z = q_y/z ⊗ q_x/y`` (e.g. ``q_c/l = q_t/l ⊗ q_c/t``, so
  ``q_c/t = q_t/l* ⊗ q_c/l``) and ``dcm(a ⊗ b) = dcm(b) @ dcm(a)``;
* kinematics ``q̇_x/y = ½ q_x/y ⊗ [0; ω_x/y expressed in X]``;
* the scalar part is kept ``>= 0`` and the norm renormalised by ``canonical``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground_sim.dynamics.vec3 import norm, norm4

Vec = NDArray[np.float64]

IDENTITY: Vec = np.array([1.0, 0.0, 0.0, 0.0])


def _components(q: ArrayLike) -> NDArray[np.float64] | list[float]:
    """A 4-vector as Python floats (the same doubles and, in the expressions below, the same roundings as
    numpy's scalars, at a fraction of their per-operation cost); a stack of quaternions stays an array."""
    v = np.asarray(q, dtype=np.float64)
    return v.tolist() if v.ndim == 1 else v


def mul(a: ArrayLike, b: ArrayLike) -> Vec:
    """Hamilton product a ⊗ b (scalar first)."""
    aw, ax, ay, az = _components(a)
    bw, bx, by, bz = _components(b)
    return np.array([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + bw * ax + ay * bz - az * by,
        aw * by + bw * ay + az * bx - ax * bz,
        aw * bz + bw * az + ax * by - ay * bx,
    ])


def conj(q: ArrayLike) -> Vec:
    """Conjugate (the inverse of a unit quaternion): q_y/x = conj(q_x/y)."""
    w, x, y, z = _components(q)
    return np.array([w, -x, -y, -z])


def canonical(q: ArrayLike) -> Vec:
    """Unit norm and non-negative scalar part (the same rotation)."""
    v = np.asarray(q, dtype=np.float64)
    if v.shape != (4,):
        raise ValueError(f"quaternion: expected 4 components, got shape {v.shape}")
    n = norm4(v)
    if not math.isfinite(n) or n == 0.0:
        raise ValueError(f"quaternion: cannot normalise {v!r}")
    v = v / n
    return -v if v[0] < 0.0 else v


def dcm(q: ArrayLike) -> NDArray[np.float64]:
    """R_xy(q_x/y): maps Y components to X components ([B20] R_cl, seed notes 1.7)."""
    q1, q2, q3, q4 = _components(q)
    return np.array([
        [1 - 2 * (q3 * q3 + q4 * q4), 2 * (q2 * q3 + q1 * q4), 2 * (q2 * q4 - q1 * q3)],
        [2 * (q2 * q3 - q1 * q4), 1 - 2 * (q2 * q2 + q4 * q4), 2 * (q3 * q4 + q1 * q2)],
        [2 * (q2 * q4 + q1 * q3), 2 * (q3 * q4 - q1 * q2), 1 - 2 * (q2 * q2 + q3 * q3)],
    ])


def from_dcm(c: ArrayLike) -> Vec:
    """Inverse of ``dcm`` (Shepperd's method: branch on the largest diagonal term for accuracy)."""
    m = np.asarray(c, dtype=np.float64)
    # dcm(q) is the transpose of the active rotation matrix; work on the active one.
    r = m.T
    tr = float(r[0, 0] + r[1, 1] + r[2, 2])
    cands = [tr, float(r[0, 0]), float(r[1, 1]), float(r[2, 2])]
    k = int(np.argmax(cands))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    return canonical(q)


def from_rotvec(phi: ArrayLike) -> Vec:
    """q = [cos(θ/2); e sin(θ/2)] for the rotation vector φ = θ e ([B20])."""
    p = np.asarray(phi, dtype=np.float64)
    th = norm(p)
    if th < 1e-12:
        return canonical(np.concatenate(([1.0], 0.5 * p)))
    return np.concatenate(([math.cos(0.5 * th)], math.sin(0.5 * th) / th * p))


def to_rotvec(q: ArrayLike) -> Vec:
    """Rotation vector θ e of a unit quaternion (θ in [0, π] after canonical)."""
    c = canonical(q)
    s = norm(c[1:])
    if s < 1e-12:
        return 2.0 * c[1:]
    return 2.0 * math.atan2(s, float(c[0])) / s * c[1:]


def angle(q: ArrayLike) -> float:
    """Rotation angle of q in [0, π], rad (e.g. of an error quaternion)."""
    c = canonical(q)
    return 2.0 * math.atan2(norm(c[1:]), float(c[0]))


def axis_rotation(axis: int, theta: float) -> Vec:
    """q_b/a for frame B rotated by θ about axis (0=x, 1=y, 2=z) of frame A."""
    q = np.zeros(4)
    q[0] = math.cos(0.5 * theta)
    q[1 + axis] = math.sin(0.5 * theta)
    return q


def derivative(q: ArrayLike, omega_x: ArrayLike) -> Vec:
    """q̇_x/y = ½ q_x/y ⊗ [0; ω_x/y in X components] ([B20] (6), seed notes G1)."""
    w = np.asarray(omega_x, dtype=np.float64)
    return 0.5 * mul(q, np.array([0.0, w[0], w[1], w[2]]))


def xi_matrix(q: ArrayLike) -> NDArray[np.float64]:
    """Ξ(q) of [B20] (16): q̇ = ½ Ξ(q) ω."""
    q1, q2, q3, q4 = np.asarray(q, dtype=np.float64)
    return np.array([
        [-q2, -q3, -q4],
        [q1, -q4, q3],
        [q4, q1, -q2],
        [-q3, q2, q1],
    ])


def omega_matrix(w: ArrayLike) -> NDArray[np.float64]:
    """Q(ω) of [B20] (6): q̇ = ½ Q(ω) q."""
    wx, wy, wz = np.asarray(w, dtype=np.float64)
    return np.array([
        [0.0, -wx, -wy, -wz],
        [wx, 0.0, wz, -wy],
        [wy, -wz, 0.0, wx],
        [wz, wy, -wx, 0.0],
    ])


def rotate(q_xy: ArrayLike, v_y: ArrayLike) -> Vec:
    """Y components of a vector -> X components, via the sandwich product (independent of ``dcm``)."""
    v = np.asarray(v_y, dtype=np.float64)
    # v_X = q* ⊗ v_Y ⊗ q is the inverse of v_Y = q ⊗ v_X ⊗ q*.
    out = mul(mul(conj(q_xy), np.array([0.0, v[0], v[1], v[2]])), q_xy)
    return out[1:]
