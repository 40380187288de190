"""The truth's equations of motion on one thruster segment, written for speed (the simulator's hot path).

Physical state (SI): ``y = [r_t, v_t, δ, δ̇, q_c/l, ω_c/i]`` as in ``vehicle.truth``; same equations,
term by term, as the vector functions (seed notes 1.3, 1.5, 1.7):

* target: ``er3bp.accel_m``; chaser relative to it: ``er3bp.diff_gravity`` (cancellation-free
  ``kepler_diff``) + ``er3bp.frame_accel`` + the thrust rotated body -> LVLH -> M;
* attitude: ``lvlh.omega_li_only``, ``quaternion.derivative`` with ω_c/l = ω_c/i - R_cl ω_l/i, and the
  full Euler equations ``rigid_body.euler_rate``.

Two things make it fast, neither changes the model:

1. Plain float arithmetic: numpy's fixed cost per call on 3-vectors made the vector spelling ~20x
   slower. ``tests/python/test_truth_rhs.py`` checks this module against the vector functions to
   rounding, so the physics stays defined there.
2. Segment variables that absorb the thrusters' rise/fall transient exactly. On a segment the body force
   and torque are F_A + F_B e^(-τ/T), N_A + N_B e^(-τ/T) (τ = t - a). Explicit RK steps on that term are
   limited to h ~ T = 5 ms at our tolerances, whatever the rest of the dynamics does. With
   Φ(τ) = ∫e^(-τ/T) = T(1 - e^(-τ/T)), Ψ(τ) = ∫Φ = T(τ - Φ), k = I⁻¹N_B, f = F_B/m, the integrated
   variables are ``z = [r_t, v_t, δ, p, q̃, u]`` with::

       ω = u + k Φ               u̇ = I⁻¹(N_A - ω × Iω)
       q = q̃ ⊗ E,  E = exp(½ k Ψ) (rotation about the fixed body axis k)
                                 q̃̇ = ½ q̃ ⊗ [0; R(E)ᵀ (u - R_cl ω_l/i)]
       δ̇ = p + Φ g,  g = C_LMᵀ R_clᵀ f (M components of a body-fixed vector)
                                 ṗ = [δ̈ without the F_B term] - Φ ω_c/m × g

   (ω_c/m = ω_c/i - ω_m/i, so ġ = ω_c/m × g as seen in M.) This is an exact change of variables:
   z = y at τ = 0 (Φ = Ψ = 0) and ``to_state`` maps back. The exponential now enters only multiplied by
   small quantities (|ω| T, |k| Ψ), so a whole segment is usually one DOP853 step. With T = 0 (ideal
   thrusters) or no transient in the segment, z = y throughout.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ground_sim import quaternion as quat
from ground_sim.dynamics.constants import AU_MPS2, DU_M, MU, TU_S, VU_MPS
from ground_sim.dynamics.lvlh import dcm_lm
from ground_sim.dynamics.primaries import MoonOrbit
from ground_sim.dynamics.vec3 import inverse3, mtv, norm
from ground_sim.vehicle.thrusters import Segment

Arr = NDArray[np.float64]
Rhs = Callable[[float, Arr], Arr]


def _kepler_diff(x0: float, x1: float, x2: float, d0: float, d1: float, d2: float) -> tuple[float, float, float]:
    """(x+δ)/|x+δ|^3 - x/|x|^3 without cancellation (``er3bp.kepler_diff``)."""
    xx = x0 * x0 + x1 * x1 + x2 * x2
    q = (2.0 * (x0 * d0 + x1 * d1 + x2 * d2) + (d0 * d0 + d1 * d1 + d2 * d2)) / xx
    s3 = (1.0 + q) ** 1.5
    f = q * (3.0 + 3.0 * q + q * q) / (1.0 + s3)
    y0, y1, y2 = x0 + d0, x1 + d1, x2 + d2
    yy = y0 * y0 + y1 * y1 + y2 * y2
    k = 1.0 / (yy * math.sqrt(yy))
    return (d0 - x0 * f) * k, (d1 - x1 * f) * k, (d2 - x2 * f) * k


def _floats3(v: Arr) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


class ChaserBody:
    """The constants every segment needs, as floats, converted once per run."""

    def __init__(self, moon: MoonOrbit, mass_kg: float, inertia: Arr, mu: float = MU) -> None:
        self.moon = moon
        self.mu = mu
        self.inv_mass = 1.0 / mass_kg
        self.inertia = inertia
        self.inertia_inv = inverse3(inertia)
        self.i_rows = tuple(_floats3(row) for row in inertia)
        self.j_rows = tuple(_floats3(row) for row in self.inertia_inv)


class SegmentDynamics:
    """The ODE ``ż = rhs(t, z)`` of one breakpoint-free segment (see module docstring), SI.

    ``z = y`` at the segment start; ``to_state(t, z)`` returns the physical state y at t.
    """

    def __init__(self, body: ChaserBody, seg: Segment) -> None:
        self.a = seg.a
        self.tc = seg.time_constant_s
        nb = seg.torque_b.tolist()
        fb = seg.force_b.tolist()
        (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = body.j_rows
        self.k = (j00 * nb[0] + j01 * nb[1] + j02 * nb[2], j10 * nb[0] + j11 * nb[1] + j12 * nb[2],
                  j20 * nb[0] + j21 * nb[1] + j22 * nb[2])                       # I⁻¹ N_B
        self.f = (fb[0] * body.inv_mass, fb[1] * body.inv_mass, fb[2] * body.inv_mass)   # F_B / m
        self.transient = self.tc > 0.0 and any(x != 0.0 for x in nb + fb)
        self._body, self._seg = body, seg
        self._rhs: Rhs | None = None

    @property
    def rhs(self) -> Rhs:
        """The right-hand side as a Python closure (built on first use: the compiled path never needs it)."""
        if self._rhs is None:
            self._rhs = self._make_rhs(self._body, self._seg)
        return self._rhs

    def _phi_psi(self, t: float) -> tuple[float, float]:
        """Φ(τ) = T(1 - e^(-τ/T)) and Ψ(τ) = T(τ - Φ), without cancellation in Φ."""
        tau = t - self.a
        phi = -self.tc * math.expm1(-tau / self.tc)
        return phi, self.tc * (tau - phi)

    def _make_rhs(self, body: ChaserBody, seg: Segment) -> Rhs:
        moon_scalars = body.moon.scalars
        mu = body.mu
        sqrt, cos, sin, expm1 = math.sqrt, math.cos, math.sin, math.expm1
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = body.i_rows
        (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = body.j_rows
        inv_m = body.inv_mass
        fa0, fa1, fa2 = (x * inv_m for x in seg.force_a.tolist())
        na0, na1, na2 = seg.torque_a.tolist()
        k0, k1, k2 = self.k
        kn = math.sqrt(k0 * k0 + k1 * k1 + k2 * k2)
        inv_kn = 1.0 / kn if kn > 0.0 else 0.0
        g0b, g1b, g2b = self.f
        t_a, tc, transient = self.a, self.tc, self.transient
        inv_du, inv_vu, inv_tu = 1.0 / DU_M, 1.0 / VU_MPS, 1.0 / TU_S
        mu1 = 1.0 - mu
        empty = np.empty

        def rhs(t: float, z: Arr) -> Arr:
            (rx, ry, rz, vx, vy, vz, dx, dy, dz, px, py, pz, s1, s2, s3, s4, ux, uy, uz) = z.tolist()
            _, w, wd, _, r_em, _ = moon_scalars(t * inv_tu)
            w2 = w * w
            if transient:
                tau = t - t_a
                phi = -tc * expm1(-tau / tc)
                half = 0.5 * kn * tc * (tau - phi)          # ½ |k| Ψ
                e0 = cos(half)
                sk = sin(half) * inv_kn
                e1, e2, e3 = k0 * sk, k1 * sk, k2 * sk
                # q = q̃ ⊗ E, ω = u + kΦ
                q1 = s1 * e0 - s2 * e1 - s3 * e2 - s4 * e3
                q2 = s1 * e1 + e0 * s2 + s3 * e3 - s4 * e2
                q3 = s1 * e2 + e0 * s3 + s4 * e1 - s2 * e3
                q4 = s1 * e3 + e0 * s4 + s2 * e2 - s3 * e1
                wx, wy, wz = ux + k0 * phi, uy + k1 * phi, uz + k2 * phi
            else:
                q1, q2, q3, q4, wx, wy, wz = s1, s2, s3, s4, ux, uy, uz
            # normalised target position / velocity and chaser offset (M components)
            x0, x1, x2 = rx * inv_du, ry * inv_du, rz * inv_du
            v0, v1, v2 = vx * inv_vu, vy * inv_vu, vz * inv_vu
            d0, d1, d2 = dx * inv_du, dy * inv_du, dz * inv_du
            # target [r̈]_M: gravity [B21] (4) + frame terms -2ω×v - ω̇×r - ω×(ω×r), ω = ν̇ ẑ
            rr = x0 * x0 + x1 * x1 + x2 * x2
            rn = sqrt(rr)
            km = mu / (rr * rn)
            p0 = x0 - r_em                  # r + r_em_vec, r_em_vec = [-r_em, 0, 0]
            pp = p0 * p0 + x1 * x1 + x2 * x2
            ke = mu1 / (pp * sqrt(pp))
            a0 = -km * x0 - ke * p0 - mu1 / (r_em * r_em) + 2.0 * w * v1 + wd * x1 + w2 * x0
            a1 = -km * x1 - ke * x1 - 2.0 * w * v0 - wd * x0 + w2 * x1
            a2 = -km * x2 - ke * x2
            # LVLH: rows i, j, k of C_LM (k = -r̂, j = -ĥ, i = j × k) and ω_l/i in L (lvlh.omega_li_only)
            c0, c1, c2 = x1 * v2 - x2 * v1, x2 * v0 - x0 * v2, x0 * v1 - x1 * v0   # h = r × v
            hn = sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            kx, ky, kz = -x0 / rn, -x1 / rn, -x2 / rn
            jx, jy, jz = -c0 / hn, -c1 / hn, -c2 / hn
            ix, iy, iz = jy * kz - jz * ky, jz * kx - jx * kz, jx * ky - jy * kx
            wl0 = iz * w * inv_tu
            wl1 = (-hn / rr + jz * w) * inv_tu
            wl2 = (-rn / hn * (c0 * a0 + c1 * a1 + c2 * a2) / hn + kz * w) * inv_tu
            # R_cl = dcm(q_c/l) (L -> C), ω_c/l = ω_c/i - R_cl ω_l/i
            r00 = 1.0 - 2.0 * (q3 * q3 + q4 * q4)
            r01 = 2.0 * (q2 * q3 + q1 * q4)
            r02 = 2.0 * (q2 * q4 - q1 * q3)
            r10 = 2.0 * (q2 * q3 - q1 * q4)
            r11 = 1.0 - 2.0 * (q2 * q2 + q4 * q4)
            r12 = 2.0 * (q3 * q4 + q1 * q2)
            r20 = 2.0 * (q2 * q4 + q1 * q3)
            r21 = 2.0 * (q3 * q4 - q1 * q2)
            r22 = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
            o0 = wx - (r00 * wl0 + r01 * wl1 + r02 * wl2)
            o1 = wy - (r10 * wl0 + r11 * wl1 + r12 * wl2)
            o2 = wz - (r20 * wl0 + r21 * wl1 + r22 * wl2)
            # steady thrust F_A/m: body -> L (R_clᵀ) -> M (C_LMᵀ)
            fl0 = r00 * fa0 + r10 * fa1 + r20 * fa2
            fl1 = r01 * fa0 + r11 * fa1 + r21 * fa2
            fl2 = r02 * fa0 + r12 * fa1 + r22 * fa2
            t0 = ix * fl0 + jx * fl1 + kx * fl2
            t1 = iy * fl0 + jy * fl1 + ky * fl2
            t2 = iz * fl0 + jz * fl1 + kz * fl2
            if transient:
                # g = M components of the body-fixed F_B/m; δ̇ = p + Φ g; ṗ gets -Φ ω_c/m × g
                gl0 = r00 * g0b + r10 * g1b + r20 * g2b
                gl1 = r01 * g0b + r11 * g1b + r21 * g2b
                gl2 = r02 * g0b + r12 * g1b + r22 * g2b
                gm0 = ix * gl0 + jx * gl1 + kx * gl2
                gm1 = iy * gl0 + jy * gl1 + ky * gl2
                gm2 = iz * gl0 + jz * gl1 + kz * gl2
                wl_0 = r00 * wx + r10 * wy + r20 * wz            # ω_c/i: body -> L -> M, minus ω_m/i
                wl_1 = r01 * wx + r11 * wy + r21 * wz
                wl_2 = r02 * wx + r12 * wy + r22 * wz
                wm0 = ix * wl_0 + jx * wl_1 + kx * wl_2
                wm1 = iy * wl_0 + jy * wl_1 + ky * wl_2
                wm2 = iz * wl_0 + jz * wl_1 + kz * wl_2 - w * inv_tu
                ddx, ddy, ddz = px + phi * gm0, py + phi * gm1, pz + phi * gm2
                t0 -= phi * (wm1 * gm2 - wm2 * gm1)
                t1 -= phi * (wm2 * gm0 - wm0 * gm2)
                t2 -= phi * (wm0 * gm1 - wm1 * gm0)
                # q̃ rate: R(E)ᵀ v = v + 2 e0 (e × v) + 2 e × (e × v), v = u - R_cl ω_l/i = ω_c/l - kΦ
                v0_, v1_, v2_ = o0 - k0 * phi, o1 - k1 * phi, o2 - k2 * phi
                c0_, c1_, c2_ = e2 * v2_ - e3 * v1_, e3 * v0_ - e1 * v2_, e1 * v1_ - e2 * v0_
                o0 = v0_ + 2.0 * (e0 * c0_ + e2 * c2_ - e3 * c1_)
                o1 = v1_ + 2.0 * (e0 * c1_ + e3 * c0_ - e1 * c2_)
                o2 = v2_ + 2.0 * (e0 * c2_ + e1 * c1_ - e2 * c0_)
            else:
                ddx, ddy, ddz = px, py, pz
            # relative gravity g(r + δ) - g(r) (the indirect term cancels) + frame terms on (δ, δ̇)
            e0_, e1_, e2_ = ddx * inv_vu, ddy * inv_vu, ddz * inv_vu
            g0, g1, g2 = _kepler_diff(x0, x1, x2, d0, d1, d2)
            h0, h1, h2 = _kepler_diff(p0, x1, x2, d0, d1, d2)
            b0 = -mu * g0 - mu1 * h0 + 2.0 * w * e1_ + wd * d1 + w2 * d0
            b1 = -mu * g1 - mu1 * h1 - 2.0 * w * e0_ - wd * d0 + w2 * d1
            b2 = -mu * g2 - mu1 * h2
            # Euler: u̇ = I⁻¹ (N_A - ω × Iω)
            l0 = i00 * wx + i01 * wy + i02 * wz
            l1 = i10 * wx + i11 * wy + i12 * wz
            l2 = i20 * wx + i21 * wy + i22 * wz
            m0 = na0 - (wy * l2 - wz * l1)
            m1 = na1 - (wz * l0 - wx * l2)
            m2 = na2 - (wx * l1 - wy * l0)
            out = empty(19)
            out[0] = vx
            out[1] = vy
            out[2] = vz
            out[3] = a0 * AU_MPS2
            out[4] = a1 * AU_MPS2
            out[5] = a2 * AU_MPS2
            out[6] = ddx
            out[7] = ddy
            out[8] = ddz
            out[9] = b0 * AU_MPS2 + t0
            out[10] = b1 * AU_MPS2 + t1
            out[11] = b2 * AU_MPS2 + t2
            # q̃̇ = ½ q̃ ⊗ [0; o]  (q̃ = q, o = ω_c/l without a transient)
            out[12] = 0.5 * (-s2 * o0 - s3 * o1 - s4 * o2)
            out[13] = 0.5 * (s1 * o0 + s3 * o2 - s4 * o1)
            out[14] = 0.5 * (s1 * o1 + s4 * o0 - s2 * o2)
            out[15] = 0.5 * (s1 * o2 + s2 * o1 - s3 * o0)
            out[16] = j00 * m0 + j01 * m1 + j02 * m2
            out[17] = j10 * m0 + j11 * m1 + j12 * m2
            out[18] = j20 * m0 + j21 * m1 + j22 * m2
            return out

        return rhs

    def to_state(self, t: float, z: Arr) -> Arr:
        """Physical state y at t from the segment variables z (a copy; y = z without a transient)."""
        y = np.array(z, dtype=np.float64)
        if not self.transient:
            return y
        phi, psi = self._phi_psi(t)
        k = np.array(self.k)
        kn = norm(k)
        e = np.concatenate(([math.cos(0.5 * kn * psi)], k * (math.sin(0.5 * kn * psi) / kn if kn > 0.0 else 0.0)))
        q = quat.mul(z[12:16], e)
        y[12:16] = q
        y[16:19] = z[16:19] + k * phi
        c_lm = dcm_lm(z[0:3], z[3:6])
        y[9:12] = z[9:12] + phi * mtv(c_lm, mtv(quat.dcm(q), np.array(self.f)))
        return y
