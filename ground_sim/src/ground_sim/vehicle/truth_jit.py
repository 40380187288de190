"""The truth's segment integration compiled with numba (nopython): right-hand side and DOP853 step loop.

Same equations as ``truth_rhs.SegmentDynamics`` (term by term, in the same order of floating-point
operations) and the same integrator as ``scipy.integrate.ode("dop853")`` (Hairer's DOP853 as scipy
compiles it: step-size control, error norm, stiffness test, solout after each accepted step), so a run
integrated here writes the same bits as one integrated by scipy; ``tests/python/test_truth_jit.py`` checks
that on pulse segments and whole runs. What changes is the cost: no Python call per right-hand side
evaluation, no integrator object per segment (the work arrays belong to the ``Truth`` and are reused).

Segment parameters travel in one float64 vector (``SEG_*`` indices below); the scaling of the state by
the per-block ATOL is done here exactly as ``Truth._segment`` does it for scipy (z / ATOL, atol = 1).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ground_sim.dynamics.constants import AU_MPS2, DU_M, MOON_RADIUS_M, TU_S, VU_MPS

# -- segment parameter vector ------------------------------------------------------------------------------
SEG_TA, SEG_TC, SEG_TRANSIENT, SEG_KN, SEG_INV_KN = 0, 1, 2, 3, 4
SEG_K, SEG_F, SEG_FA, SEG_NA = 5, 8, 11, 14          # 3 each: I⁻¹N_B, F_B/m, F_A/m, N_A
SEG_I, SEG_J = 17, 26                                 # 9 each: inertia and its inverse, row-major
SEG_MU, SEG_ECC, SEG_NU0, SEG_M0 = 35, 36, 37, 38
SEG_P, SEG_P15, SEG_P3, SEG_SQRTP, SEG_BETA = 39, 40, 41, 42, 43
SEG_SIZE = 44

N_STATE = 19
_INV_DU, _INV_VU, _INV_TU = 1.0 / DU_M, 1.0 / VU_MPS, 1.0 / TU_S
_KEPLER_MAX_ITER = 30

# Integrator return codes (scipy's idid where one exists).
DONE, CROSSED, TOO_MANY_STEPS, STEP_TOO_SMALL, STIFF = 1, 2, -2, -3, -4


@njit(cache=True, nogil=True)
def moon_scalars(t: float, p: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """``MoonOrbit.scalars`` (ν, ν̇, ν̈, ν⃛, r_em, ṙ_em) at t (TU)."""
    e = p[SEG_ECC]
    if e == 0.0:
        nu = p[SEG_NU0] + t
    else:
        m = p[SEG_M0] + t
        big_e = m + e * math.sin(m)
        for _ in range(_KEPLER_MAX_ITER):
            f = big_e - e * math.sin(big_e) - m
            d = f / (1.0 - e * math.cos(big_e))
            big_e -= d
            if abs(d) < 1e-15 * max(1.0, abs(big_e)):
                break
        beta = p[SEG_BETA]
        nu = big_e + 2.0 * math.atan2(beta * math.sin(big_e), 1.0 - beta * math.cos(big_e))
    s, c = math.sin(nu), math.cos(nu)
    k = 1.0 + e * c
    k3 = k ** 3.0
    p3 = p[SEG_P3]
    nu_dot = k * k / p[SEG_P15]
    nu_ddot = -2.0 * e * s * k3 / p3
    nu_dddot = -2.0 * e * (c * k3 - 3.0 * e * s * s * k * k) / p3 * nu_dot
    return nu, nu_dot, nu_ddot, nu_dddot, p[SEG_P] / k, e * s / p[SEG_SQRTP]


@njit(cache=True, nogil=True)
def _kepler_diff(x0: float, x1: float, x2: float, d0: float, d1: float, d2: float) -> tuple[float, float, float]:
    xx = x0 * x0 + x1 * x1 + x2 * x2
    q = (2.0 * (x0 * d0 + x1 * d1 + x2 * d2) + (d0 * d0 + d1 * d1 + d2 * d2)) / xx
    s3 = (1.0 + q) ** 1.5
    f = q * (3.0 + 3.0 * q + q * q) / (1.0 + s3)
    y0, y1, y2 = x0 + d0, x1 + d1, x2 + d2
    yy = y0 * y0 + y1 * y1 + y2 * y2
    k = 1.0 / (yy * math.sqrt(yy))
    return (d0 - x0 * f) * k, (d1 - x1 * f) * k, (d2 - x2 * f) * k


@njit(cache=True, nogil=True)
def rhs(t: float, z: np.ndarray, out: np.ndarray, p: np.ndarray) -> None:
    """ż = f(t, z) of one segment into ``out`` (``SegmentDynamics.rhs``)."""
    rx, ry, rz, vx, vy, vz = z[0], z[1], z[2], z[3], z[4], z[5]
    dx, dy, dz, px, py, pz = z[6], z[7], z[8], z[9], z[10], z[11]
    s1, s2, s3, s4, ux, uy, uz = z[12], z[13], z[14], z[15], z[16], z[17], z[18]
    _, w, wd, _, r_em, _ = moon_scalars(t * _INV_TU, p)
    w2 = w * w
    mu = p[SEG_MU]
    mu1 = 1.0 - mu
    transient = p[SEG_TRANSIENT] != 0.0
    k0, k1, k2 = p[SEG_K], p[SEG_K + 1], p[SEG_K + 2]
    phi = 0.0
    e0 = e1 = e2 = e3 = 0.0
    if transient:
        tc = p[SEG_TC]
        tau = t - p[SEG_TA]
        phi = -tc * math.expm1(-tau / tc)
        half = 0.5 * p[SEG_KN] * tc * (tau - phi)
        e0 = math.cos(half)
        sk = math.sin(half) * p[SEG_INV_KN]
        e1, e2, e3 = k0 * sk, k1 * sk, k2 * sk
        q1 = s1 * e0 - s2 * e1 - s3 * e2 - s4 * e3
        q2 = s1 * e1 + e0 * s2 + s3 * e3 - s4 * e2
        q3 = s1 * e2 + e0 * s3 + s4 * e1 - s2 * e3
        q4 = s1 * e3 + e0 * s4 + s2 * e2 - s3 * e1
        wx, wy, wz = ux + k0 * phi, uy + k1 * phi, uz + k2 * phi
    else:
        q1, q2, q3, q4, wx, wy, wz = s1, s2, s3, s4, ux, uy, uz
    x0, x1, x2 = rx * _INV_DU, ry * _INV_DU, rz * _INV_DU
    v0, v1, v2 = vx * _INV_VU, vy * _INV_VU, vz * _INV_VU
    d0, d1, d2 = dx * _INV_DU, dy * _INV_DU, dz * _INV_DU
    rr = x0 * x0 + x1 * x1 + x2 * x2
    rn = math.sqrt(rr)
    km = mu / (rr * rn)
    p0 = x0 - r_em
    pp = p0 * p0 + x1 * x1 + x2 * x2
    ke = mu1 / (pp * math.sqrt(pp))
    a0 = -km * x0 - ke * p0 - mu1 / (r_em * r_em) + 2.0 * w * v1 + wd * x1 + w2 * x0
    a1 = -km * x1 - ke * x1 - 2.0 * w * v0 - wd * x0 + w2 * x1
    a2 = -km * x2 - ke * x2
    c0, c1, c2 = x1 * v2 - x2 * v1, x2 * v0 - x0 * v2, x0 * v1 - x1 * v0
    hn = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    kx, ky, kz = -x0 / rn, -x1 / rn, -x2 / rn
    jx, jy, jz = -c0 / hn, -c1 / hn, -c2 / hn
    ix, iy, iz = jy * kz - jz * ky, jz * kx - jx * kz, jx * ky - jy * kx
    wl0 = iz * w * _INV_TU
    wl1 = (-hn / rr + jz * w) * _INV_TU
    wl2 = (-rn / hn * (c0 * a0 + c1 * a1 + c2 * a2) / hn + kz * w) * _INV_TU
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
    fa0, fa1, fa2 = p[SEG_FA], p[SEG_FA + 1], p[SEG_FA + 2]
    fl0 = r00 * fa0 + r10 * fa1 + r20 * fa2
    fl1 = r01 * fa0 + r11 * fa1 + r21 * fa2
    fl2 = r02 * fa0 + r12 * fa1 + r22 * fa2
    t0 = ix * fl0 + jx * fl1 + kx * fl2
    t1 = iy * fl0 + jy * fl1 + ky * fl2
    t2 = iz * fl0 + jz * fl1 + kz * fl2
    if transient:
        g0b, g1b, g2b = p[SEG_F], p[SEG_F + 1], p[SEG_F + 2]
        gl0 = r00 * g0b + r10 * g1b + r20 * g2b
        gl1 = r01 * g0b + r11 * g1b + r21 * g2b
        gl2 = r02 * g0b + r12 * g1b + r22 * g2b
        gm0 = ix * gl0 + jx * gl1 + kx * gl2
        gm1 = iy * gl0 + jy * gl1 + ky * gl2
        gm2 = iz * gl0 + jz * gl1 + kz * gl2
        wl_0 = r00 * wx + r10 * wy + r20 * wz
        wl_1 = r01 * wx + r11 * wy + r21 * wz
        wl_2 = r02 * wx + r12 * wy + r22 * wz
        wm0 = ix * wl_0 + jx * wl_1 + kx * wl_2
        wm1 = iy * wl_0 + jy * wl_1 + ky * wl_2
        wm2 = iz * wl_0 + jz * wl_1 + kz * wl_2 - w * _INV_TU
        ddx, ddy, ddz = px + phi * gm0, py + phi * gm1, pz + phi * gm2
        t0 -= phi * (wm1 * gm2 - wm2 * gm1)
        t1 -= phi * (wm2 * gm0 - wm0 * gm2)
        t2 -= phi * (wm0 * gm1 - wm1 * gm0)
        v0_, v1_, v2_ = o0 - k0 * phi, o1 - k1 * phi, o2 - k2 * phi
        c0_, c1_, c2_ = e2 * v2_ - e3 * v1_, e3 * v0_ - e1 * v2_, e1 * v1_ - e2 * v0_
        o0 = v0_ + 2.0 * (e0 * c0_ + e2 * c2_ - e3 * c1_)
        o1 = v1_ + 2.0 * (e0 * c1_ + e3 * c0_ - e1 * c2_)
        o2 = v2_ + 2.0 * (e0 * c2_ + e1 * c1_ - e2 * c0_)
    else:
        ddx, ddy, ddz = px, py, pz
    e0_, e1_ = ddx * _INV_VU, ddy * _INV_VU
    g0, g1, g2 = _kepler_diff(x0, x1, x2, d0, d1, d2)
    h0, h1, h2 = _kepler_diff(p0, x1, x2, d0, d1, d2)
    b0 = -mu * g0 - mu1 * h0 + 2.0 * w * e1_ + wd * d1 + w2 * d0
    b1 = -mu * g1 - mu1 * h1 - 2.0 * w * e0_ - wd * d0 + w2 * d1
    b2 = -mu * g2 - mu1 * h2
    i00, i01, i02 = p[SEG_I], p[SEG_I + 1], p[SEG_I + 2]
    i10, i11, i12 = p[SEG_I + 3], p[SEG_I + 4], p[SEG_I + 5]
    i20, i21, i22 = p[SEG_I + 6], p[SEG_I + 7], p[SEG_I + 8]
    l0 = i00 * wx + i01 * wy + i02 * wz
    l1 = i10 * wx + i11 * wy + i12 * wz
    l2 = i20 * wx + i21 * wy + i22 * wz
    m0 = p[SEG_NA] - (wy * l2 - wz * l1)
    m1 = p[SEG_NA + 1] - (wz * l0 - wx * l2)
    m2 = p[SEG_NA + 2] - (wx * l1 - wy * l0)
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
    out[12] = 0.5 * (-s2 * o0 - s3 * o1 - s4 * o2)
    out[13] = 0.5 * (s1 * o0 + s3 * o2 - s4 * o1)
    out[14] = 0.5 * (s1 * o1 + s4 * o0 - s2 * o2)
    out[15] = 0.5 * (s1 * o2 + s2 * o1 - s3 * o0)
    j = SEG_J
    out[16] = p[j] * m0 + p[j + 1] * m1 + p[j + 2] * m2
    out[17] = p[j + 3] * m0 + p[j + 4] * m1 + p[j + 5] * m2
    out[18] = p[j + 6] * m0 + p[j + 7] * m1 + p[j + 8] * m2


@njit(cache=True, nogil=True)
def _scaled(t: float, zs: np.ndarray, out: np.ndarray, p: np.ndarray, atol: np.ndarray, inv_atol: np.ndarray,
            z: np.ndarray) -> None:
    """The right-hand side of the scaled state zs = z / ATOL (``Truth._segment``'s ``scaled``)."""
    for i in range(N_STATE):
        z[i] = zs[i] * atol[i]
    rhs(t, z, out, p)
    for i in range(N_STATE):
        out[i] = out[i] * inv_atol[i]


@njit(cache=True, nogil=True)
def _impact_g(z: np.ndarray) -> tuple[float, float]:
    cx, cy, cz = z[0] + z[6], z[1] + z[7], z[2] + z[8]
    return (math.sqrt(cx * cx + cy * cy + cz * cz) - MOON_RADIUS_M,
            math.sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]) - MOON_RADIUS_M)


# DOP853 coefficients (Hairer, Nørsett & Wanner; the values scipy's dop853 uses).
C2, C3, C4, C5 = 0.526001519587677318785587544488e-01, 0.789002279381515978178381316732e-01, \
    0.118350341907227396726757197510e+00, 0.281649658092772603273242802490e+00
C6, C7, C8, C9 = 0.333333333333333333333333333333e+00, 0.25e+00, 0.307692307692307692307692307692e+00, \
    0.651282051282051282051282051282e+00
C10, C11 = 0.6e+00, 0.857142857142857142857142857142e+00
B1, B6, B7, B8 = 5.42937341165687622380535766363e-2, 4.45031289275240888144113950566e0, \
    1.89151789931450038304281599044e0, -5.8012039600105847814672114227e0
B9, B10, B11, B12 = 3.1116436695781989440891606237e-1, -1.52160949662516078556178806805e-1, \
    2.01365400804030348374776537501e-1, 4.47106157277725905176885569043e-2
BHH1, BHH2, BHH3 = 0.244094488188976377952755905512e+00, 0.733846688281611857341361741547e+00, \
    0.220588235294117647058823529412e-01
ER1, ER6, ER7, ER8 = 0.1312004499419488073250102996e-01, -0.1225156446376204440720569753e+01, \
    -0.4957589496572501915214079952e+00, 0.1664377182454986536961530415e+01
ER9, ER10, ER11, ER12 = -0.3503288487499736816886487290e+00, 0.3341791187130174790297318841e+00, \
    0.8192320648511571246570742613e-01, -0.2235530786388629525884427845e-01
A21 = 5.26001519587677318785587544488e-2
A31, A32 = 1.97250569845378994544595329183e-2, 5.91751709536136983633785987549e-2
A41, A43 = 2.95875854768068491816892993775e-2, 8.87627564304205475450678981324e-2
A51, A53, A54 = 2.41365134159266685502369798665e-1, -8.84549479328286085344864962717e-1, \
    9.24834003261792003115737966543e-1
A61, A64, A65 = 3.7037037037037037037037037037e-2, 1.70828608729473871279604482173e-1, \
    1.25467687566822425016691814123e-1
A71, A74, A75, A76 = 3.7109375e-2, 1.70252211019544039314978060272e-1, 6.02165389804559606850219397283e-2, \
    -1.7578125e-2
A81, A84, A85 = 3.70920001185047927108779319836e-2, 1.70383925712239993810214054705e-1, \
    1.07262030446373284651809199168e-1
A86, A87 = -1.53194377486244017527936158236e-2, 8.27378916381402288758473766002e-3
A91, A94, A95 = 6.24110958716075717114429577812e-1, -3.36089262944694129406857109825e0, \
    -8.68219346841726006818189891453e-1
A96, A97, A98 = 2.75920996994467083049415600797e1, 2.01540675504778934086186788979e1, \
    -4.34898841810699588477366255144e1
A101, A104, A105 = 4.77662536438264365890433908527e-1, -2.48811461997166764192642586468e0, \
    -5.90290826836842996371446475743e-1
A106, A107, A108, A109 = 2.12300514481811942347288949897e1, 1.52792336328824235832596922938e1, \
    -3.32882109689848629194453265587e1, -2.03312017085086261358222928593e-2
A111, A114, A115 = -9.3714243008598732571704021658e-1, 5.18637242884406370830023853209e0, \
    1.09143734899672957818500254654e0
A116, A117, A118 = -8.14978701074692612513997267357e0, -1.85200656599969598641566180701e1, \
    2.27394870993505042818970056734e1
A119, A1110 = 2.49360555267965238987089396762e0, -3.0467644718982195003823669022e0
A121, A124, A125 = 2.27331014751653820792359768449e0, -1.05344954667372501984066689879e1, \
    -2.00087205822486249909675718444e0
A126, A127, A128 = -1.79589318631187989172765950534e1, 2.79488845294199600508499808837e1, \
    -2.85899827713502369474065508674e0
A129, A1210, A1211 = -8.87285693353062954433549289258e0, 1.23605671757943030647266201528e1, \
    6.43392746015763530355970484046e-1

_UROUND = 2.220446049250313e-16
_SAFE, _FAC1, _FAC2, _NSTIFF = 0.9, 0.3, 6.0, 1000      # scipy ode("dop853") defaults (dfactor, ifactor)


@njit(cache=True, nogil=True)
def integrate(a: float, b: float, y: np.ndarray, h: float, hmax: float, rtol: float, nmax: int, p: np.ndarray,
              atol: np.ndarray, inv_atol: np.ndarray, work: np.ndarray, last_z: np.ndarray) -> tuple[int, float]:
    """Integrate the segment [a, b] from the physical state y (overwritten with the state at b).

    The step loop of scipy's dop853 (iout = 1, scalar atol = 1 on z / ATOL, fac1 = 0.3, fac2 = 6,
    safety 0.9, beta 0): ``h`` is the first step, ``hmax`` <= 0 means b - a. After every accepted step
    the impact functions are tested like ``Truth._segment``'s ``after_step``; on a fall through zero it
    stops and returns ``(CROSSED, t)`` with ``last_z`` the physical state at the start of that step.
    Otherwise ``(DONE, b)`` or a negative scipy code. ``work``: (14, 19) scratch, reused.
    """
    n = N_STATE
    zs, k1, k2, k3, k4, k5 = work[0], work[1], work[2], work[3], work[4], work[5]
    k6, k7, k8, k9, k10, y1, zt = work[6], work[7], work[8], work[9], work[10], work[11], work[12]
    for i in range(n):
        zs[i] = y[i] * inv_atol[i]
    g_last0, g_last1 = _impact_g(y)
    t_last = a
    x = a
    xend = b
    if hmax <= 0.0:
        hmax = xend - x
    facold = 1.0e-4
    expo1 = 1.25e-1
    facc1 = 1.0 / _FAC1
    facc2 = 1.0 / _FAC2
    posneg = math.copysign(1.0, xend - x)
    atoli = 1.0
    rtoli = rtol
    hlamb = 0.0
    iasti = 0
    nonsti = 0
    reject = False
    last = False
    nstep = 0
    naccept = 0
    _scaled(x, zs, k1, p, atol, inv_atol, zt)
    hmax = abs(hmax)
    # solout at the initial point (as scipy calls it), then after every accepted step
    for i in range(n):
        zt[i] = zs[i] * atol[i]
    g0, g1 = _impact_g(zt)
    if (g_last0 >= 0.0 and g0 <= 0.0) or (g_last1 >= 0.0 and g1 <= 0.0):
        for i in range(n):
            last_z[i] = y[i]
        return CROSSED, t_last
    t_last, g_last0, g_last1 = x, g0, g1
    for i in range(n):
        last_z[i] = zt[i]
    while True:
        if nstep > nmax:
            return TOO_MANY_STEPS, x
        if 0.1 * abs(h) <= abs(x) * _UROUND:
            return STEP_TOO_SMALL, x
        if (x + (1.01 * h) - xend) * posneg > 0.0:
            h = xend - x
            last = True
        nstep += 1
        for i in range(n):
            y1[i] = zs[i] + h * A21 * k1[i]
        _scaled(x + C2 * h, y1, k2, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A31 * k1[i] + A32 * k2[i])
        _scaled(x + C3 * h, y1, k3, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A41 * k1[i] + A43 * k3[i])
        _scaled(x + C4 * h, y1, k4, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A51 * k1[i] + A53 * k3[i] + A54 * k4[i])
        _scaled(x + C5 * h, y1, k5, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A61 * k1[i] + A64 * k4[i] + A65 * k5[i])
        _scaled(x + C6 * h, y1, k6, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A71 * k1[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i])
        _scaled(x + C7 * h, y1, k7, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A81 * k1[i] + A84 * k4[i] + A85 * k5[i] + A86 * k6[i] + A87 * k7[i])
        _scaled(x + C8 * h, y1, k8, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A91 * k1[i] + A94 * k4[i] + A95 * k5[i] + A96 * k6[i] + A97 * k7[i] + A98 * k8[i])
        _scaled(x + C9 * h, y1, k9, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A101 * k1[i] + A104 * k4[i] + A105 * k5[i] + A106 * k6[i] + A107 * k7[i]
                                 + A108 * k8[i] + A109 * k9[i])
        _scaled(x + C10 * h, y1, k10, p, atol, inv_atol, zt)
        for i in range(n):
            y1[i] = zs[i] + h * (A111 * k1[i] + A114 * k4[i] + A115 * k5[i] + A116 * k6[i] + A117 * k7[i]
                                 + A118 * k8[i] + A119 * k9[i] + A1110 * k10[i])
        _scaled(x + C11 * h, y1, k2, p, atol, inv_atol, zt)
        xph = x + h
        for i in range(n):
            y1[i] = zs[i] + h * (A121 * k1[i] + A124 * k4[i] + A125 * k5[i] + A126 * k6[i] + A127 * k7[i]
                                 + A128 * k8[i] + A129 * k9[i] + A1210 * k10[i] + A1211 * k2[i])
        _scaled(xph, y1, k3, p, atol, inv_atol, zt)
        for i in range(n):
            k4[i] = B1 * k1[i] + B6 * k6[i] + B7 * k7[i] + B8 * k8[i] + B9 * k9[i] + B10 * k10[i] + B11 * k2[i] \
                + B12 * k3[i]
            k5[i] = zs[i] + h * k4[i]
        err = 0.0
        err2 = 0.0
        for i in range(n):
            sk = atoli + rtoli * max(abs(zs[i]), abs(k5[i]))
            erri = k4[i] - BHH1 * k1[i] - BHH2 * k9[i] - BHH3 * k3[i]
            q = erri / sk
            err2 = err2 + q * q
            erri = ER1 * k1[i] + ER6 * k6[i] + ER7 * k7[i] + ER8 * k8[i] + ER9 * k9[i] + ER10 * k10[i] \
                + ER11 * k2[i] + ER12 * k3[i]
            q = erri / sk
            err = err + q * q
        deno = err + 0.01 * err2
        if deno <= 0.0:
            deno = 1.0
        err = abs(h) * err * math.sqrt(1.0 / (n * deno))
        fac11 = err ** expo1
        fac = fac11 / 1.0            # / facold**beta with beta = 0
        fac = max(facc2, min(facc1, fac / _SAFE))
        hnew = h / fac
        if err <= 1.0:
            facold = max(err, 1.0e-4)
            naccept += 1
            _scaled(xph, k5, k4, p, atol, inv_atol, zt)
            if naccept % _NSTIFF == 0 or iasti > 0:
                stnum = 0.0
                stden = 0.0
                for i in range(n):
                    d1 = k4[i] - k3[i]
                    d2 = k5[i] - y1[i]
                    stnum = stnum + d1 * d1
                    stden = stden + d2 * d2
                if stden > 0.0:
                    hlamb = abs(h) * math.sqrt(stnum / stden)
                if hlamb > 6.1:
                    nonsti = 0
                    iasti += 1
                    if iasti == 15:
                        return STIFF, x
                else:
                    nonsti += 1
                    if nonsti == 6:
                        iasti = 0
            for i in range(n):
                k1[i] = k4[i]
                zs[i] = k5[i]
            x = xph
            for i in range(n):
                zt[i] = zs[i] * atol[i]
            g0, g1 = _impact_g(zt)
            if (g_last0 >= 0.0 and g0 <= 0.0) or (g_last1 >= 0.0 and g1 <= 0.0):
                return CROSSED, t_last
            t_last, g_last0, g_last1 = x, g0, g1
            for i in range(n):
                last_z[i] = zt[i]
            if last:
                for i in range(n):
                    y[i] = zt[i]
                return DONE, b
            if abs(hnew) > hmax:
                hnew = posneg * hmax
            if reject:
                hnew = posneg * min(abs(hnew), abs(h))
            reject = False
        else:
            hnew = h / min(facc1, facc1 / _SAFE)
            reject = True
            last = False
        h = hnew
    return DONE, b


def segment_parameters(out: np.ndarray, *, t_a: float, tc: float, transient: bool, k: tuple[float, float, float],
                       f: tuple[float, float, float], force_a: tuple[float, float, float],
                       torque_a: tuple[float, float, float], inv_mass: float) -> None:
    """Fill the per-segment entries of a parameter vector (the body and Moon entries are set once)."""
    k0, k1, k2 = k
    kn = math.sqrt(k0 * k0 + k1 * k1 + k2 * k2)
    out[SEG_TA] = t_a
    out[SEG_TC] = tc
    out[SEG_TRANSIENT] = 1.0 if transient else 0.0
    out[SEG_KN] = kn
    out[SEG_INV_KN] = 1.0 / kn if kn > 0.0 else 0.0
    out[SEG_K:SEG_K + 3] = k
    out[SEG_F:SEG_F + 3] = f
    out[SEG_FA:SEG_FA + 3] = [x * inv_mass for x in force_a]
    out[SEG_NA:SEG_NA + 3] = torque_a


# -- snapshot ---------------------------------------------------------------------------------------------
# ``Truth.snapshot``'s numpy reference evaluates its dot products and 3x3 products with the element-by-element
# helpers of ``dynamics/vec3.py`` (left to right, one rounding per operation, no BLAS: OpenBLAS chooses its
# kernel, with or without fused multiply-adds, by CPU model). ``_dot``, ``_mv``, ``_mvt`` spell the same
# order, so the compiled snapshot reproduces the numpy one bit for bit on every machine
# (``tests/python/test_truth_jit.py``). numba does not contract a * b + c into an fma unless asked.

@njit(cache=True, nogil=True)
def _dot(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> float:
    """``vec3.dot``."""
    return a0 * b0 + a1 * b1 + a2 * b2


@njit(cache=True, nogil=True)
def _mv(m: np.ndarray, v0: float, v1: float, v2: float, out: np.ndarray, o: int) -> None:
    """``vec3.mv`` (m v) into out[o:o+3]."""
    for i in range(3):
        out[o + i] = m[i, 0] * v0 + m[i, 1] * v1 + m[i, 2] * v2


@njit(cache=True, nogil=True)
def _mvt(m: np.ndarray, v0: float, v1: float, v2: float, out: np.ndarray, o: int) -> None:
    """``vec3.mtv`` (mᵀ v) into out[o:o+3]."""
    for i in range(3):
        out[o + i] = m[0, i] * v0 + m[1, i] * v1 + m[2, i] * v2


@njit(cache=True, nogil=True)
def _cross(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> tuple[float, float, float]:
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, nogil=True)
def _grad_g_mv(x0: float, x1: float, x2: float, v0: float, v1: float, v2: float,
               g: np.ndarray, tmp: np.ndarray) -> tuple[float, float, float]:
    """``er3bp._grad_g(x) @ v``: -(I - 3 x xᵀ / |x|²) / |x|³, then the product."""
    rr = _dot(x0, x1, x2, x0, x1, x2)
    n = math.sqrt(rr)
    den = rr * n
    x = (x0, x1, x2)
    for i in range(3):
        for j in range(3):
            eye = 1.0 if i == j else 0.0
            g[i, j] = -(eye - 3.0 * (x[i] * x[j]) / rr) / den
    _mv(g, v0, v1, v2, tmp, 0)
    return tmp[0], tmp[1], tmp[2]


@njit(cache=True, nogil=True)
def _canonical4(q0: float, q1: float, q2: float, q3: float, out: np.ndarray, o: int) -> None:
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)     # vec3.norm4
    a0, a1, a2, a3 = q0 / n, q1 / n, q2 / n, q3 / n
    if a0 < 0.0:
        a0, a1, a2, a3 = -a0, -a1, -a2, -a3
    out[o], out[o + 1], out[o + 2], out[o + 3] = a0, a1, a2, a3


@njit(cache=True, nogil=True)
def _dcm(q: np.ndarray, o: int, m: np.ndarray) -> None:
    q1, q2, q3, q4 = q[o], q[o + 1], q[o + 2], q[o + 3]
    m[0, 0] = 1 - 2 * (q3 * q3 + q4 * q4)
    m[0, 1] = 2 * (q2 * q3 + q1 * q4)
    m[0, 2] = 2 * (q2 * q4 - q1 * q3)
    m[1, 0] = 2 * (q2 * q3 - q1 * q4)
    m[1, 1] = 1 - 2 * (q2 * q2 + q4 * q4)
    m[1, 2] = 2 * (q3 * q4 + q1 * q2)
    m[2, 0] = 2 * (q2 * q4 + q1 * q3)
    m[2, 1] = 2 * (q3 * q4 - q1 * q2)
    m[2, 2] = 1 - 2 * (q2 * q2 + q3 * q3)


# output layout of ``snapshot`` (TruthSnapshot fields)
SN_RANGE, SN_RHO, SN_RHO_DOT, SN_Q_CL, SN_W_CI, SN_W_CL, SN_Q_CT = 0, 1, 4, 7, 11, 14, 17
SN_RHO_PP, SN_RHO_PP_DOT, SN_TR, SN_TV, SN_CR, SN_CV, SN_NU = 21, 24, 27, 30, 33, 36, 39
SN_C_LM, SN_W_LI, SN_W_LI_DOT, SN_R_L, SN_R_EM_L = 40, 49, 52, 55, 58
SN_SIZE = 61
_TU2 = TU_S**2


@njit(cache=True, nogil=True)
def snapshot(t: float, y: np.ndarray, p: np.ndarray, q_tl: np.ndarray, w_tl: np.ndarray, rpc: np.ndarray,
             rpt: np.ndarray, powers: np.ndarray, out: np.ndarray, scratch: np.ndarray) -> None:
    """``Truth.snapshot`` (the same formulas: er3bp.accel_m, jerk_m, lvlh.kinematics_from, dcm_lm) into out.

    ``scratch``: (14, 3) work rows, reused. ``powers`` = [2.0, 3.0]: exponents read at run time, so that x**2 and x**3 are libm's pow as in
    Python rather than a multiplication the compiler would substitute.
    """
    c = scratch[0:3, :]
    g = scratch[3:6, :]
    rcl = scratch[6:9, :]
    rtl = scratch[9:12, :]
    tmp = scratch[12, :]
    tmp2 = scratch[13, :]
    mu = p[SEG_MU]
    mu1 = 1.0 - mu
    nu, nd, ndd, nddd, rem, remd = moon_scalars(t / TU_S, p)
    e0 = -rem                                   # r_em_vec = [-r_em, 0, 0]
    ed0 = -remd                                 # r_em_vec_dot
    r0, r1, r2 = y[0] / DU_M, y[1] / DU_M, y[2] / DU_M
    v0, v1, v2 = y[3] / VU_MPS, y[4] / VU_MPS, y[5] / VU_MPS
    # gravity(r) = -mu inv(r) - (1 - mu) (inv(d) - inv(r_em_vec)), inv(x) = x / (|x|² |x|)
    d0, d1, d2 = r0 + e0, r1 + 0.0, r2 + 0.0
    rr = _dot(r0, r1, r2, r0, r1, r2)
    kr = rr * math.sqrt(rr)
    dd = _dot(d0, d1, d2, d0, d1, d2)
    kd = dd * math.sqrt(dd)
    ee = _dot(e0, 0.0, 0.0, e0, 0.0, 0.0)
    ke = ee * math.sqrt(ee)
    ie0, ie1, ie2 = e0 / ke, 0.0 / ke, 0.0 / ke
    ga0 = -mu * (r0 / kr) - mu1 * (d0 / kd - ie0)
    ga1 = -mu * (r1 / kr) - mu1 * (d1 / kd - ie1)
    ga2 = -mu * (r2 / kr) - mu1 * (d2 / kd - ie2)
    # frame_accel: -2 ω×v - ω̇×r - ω×(ω×r), ω = [0, 0, ν̇], ω̇ = [0, 0, ν̈]
    wv = _cross(0.0, 0.0, nd, v0, v1, v2)
    wdr = _cross(0.0, 0.0, ndd, r0, r1, r2)
    wr = _cross(0.0, 0.0, nd, r0, r1, r2)
    wwr = _cross(0.0, 0.0, nd, wr[0], wr[1], wr[2])
    a0 = ga0 + (-2.0 * wv[0] - wdr[0] - wwr[0])
    a1 = ga1 + (-2.0 * wv[1] - wdr[1] - wwr[1])
    a2 = ga2 + (-2.0 * wv[2] - wdr[2] - wwr[2])
    # jerk_m
    gr = _grad_g_mv(r0, r1, r2, v0, v1, v2, g, tmp)
    gd = _grad_g_mv(d0, d1, d2, v0 + ed0, v1 + 0.0, v2 + 0.0, g, tmp)
    ge = _grad_g_mv(e0, 0.0, 0.0, ed0, 0.0, 0.0, g, tmp)
    wdv = _cross(0.0, 0.0, ndd, v0, v1, v2)
    wa = _cross(0.0, 0.0, nd, a0, a1, a2)
    wddr = _cross(0.0, 0.0, nddd, r0, r1, r2)
    wdwr = _cross(0.0, 0.0, ndd, wr[0], wr[1], wr[2])
    wwdr = _cross(0.0, 0.0, nd, wdr[0], wdr[1], wdr[2])
    wwv = _cross(0.0, 0.0, nd, wv[0], wv[1], wv[2])
    jk = tmp2
    for i in range(3):
        gdot = mu * gr[i] + mu1 * (gd[i] - ge[i])
        jk[i] = (gdot - 2.0 * wdv[i] - 2.0 * wa[i] - wddr[i] - wdv[i] - wdwr[i] - wwdr[i] - wwv[i])
    # kinematics_from
    h0, h1, h2 = _cross(r0, r1, r2, v0, v1, v2)
    hn = math.sqrt(_dot(h0, h1, h2, h0, h1, h2))
    rn = math.sqrt(_dot(r0, r1, r2, r0, r1, r2))
    zh0, zh1, zh2 = h0 / hn, h1 / hn, h2 / hn
    rdot = _dot(r0, r1, r2, v0, v1, v2) / rn
    ra = _cross(r0, r1, r2, a0, a1, a2)
    hdot = _dot(h0, h1, h2, ra[0], ra[1], ra[2]) / hn
    za = _dot(zh0, zh1, zh2, a0, a1, a2)
    zj = _dot(zh0, zh1, zh2, jk[0], jk[1], jk[2])   # tmp2 (the jerk) is free again below
    p2, p3 = powers[0], powers[1]
    wlm0, wlm1, wlm2 = 0.0, -hn / rn ** p2, -rn / hn * za
    wdlm0 = 0.0
    wdlm1 = -hdot / rn ** p2 + 2.0 * hn * rdot / rn ** p3
    wdlm2 = -rn / hn * ((rdot / rn - 2.0 * hdot / hn) * za + zj)
    # dcm_lm(r, v): rows i = j × k, j = -h/|h|, k = -r/|r|
    nr = math.sqrt(_dot(r0, r1, r2, r0, r1, r2))
    k0, k1, k2 = -r0 / nr, -r1 / nr, -r2 / nr
    nh = math.sqrt(_dot(h0, h1, h2, h0, h1, h2))
    j0, j1, j2 = -h0 / nh, -h1 / nh, -h2 / nh
    i0, i1, i2 = _cross(j0, j1, j2, k0, k1, k2)
    c[0, 0], c[0, 1], c[0, 2] = i0, i1, i2
    c[1, 0], c[1, 1], c[1, 2] = j0, j1, j2
    c[2, 0], c[2, 1], c[2, 2] = k0, k1, k2
    _mv(c, 0.0, 0.0, nd, tmp, 0)
    wmi0, wmi1, wmi2 = tmp[0], tmp[1], tmp[2]
    wli0, wli1, wli2 = wlm0 + wmi0, wlm1 + wmi1, wlm2 + wmi2
    _mv(c, 0.0, 0.0, ndd, tmp, 0)
    cx = _cross(wlm0, wlm1, wlm2, wmi0, wmi1, wmi2)
    out[SN_W_LI_DOT] = (wdlm0 + tmp[0] - cx[0]) / _TU2
    out[SN_W_LI_DOT + 1] = (wdlm1 + tmp[1] - cx[1]) / _TU2
    out[SN_W_LI_DOT + 2] = (wdlm2 + tmp[2] - cx[2]) / _TU2
    _mv(c, r0, r1, r2, out, SN_R_L)
    _mv(c, e0, 0.0, 0.0, out, SN_R_EM_L)
    for i in range(3):
        out[SN_R_L + i] = out[SN_R_L + i] * DU_M
        out[SN_R_EM_L + i] = out[SN_R_EM_L + i] * DU_M
    # the snapshot proper
    wl0, wl1, wl2 = wlm0 / TU_S, wlm1 / TU_S, wlm2 / TU_S
    _mv(c, y[6], y[7], y[8], out, SN_RHO)
    rho0, rho1, rho2 = out[SN_RHO], out[SN_RHO + 1], out[SN_RHO + 2]
    _mv(c, y[9], y[10], y[11], tmp, 0)
    cr = _cross(wl0, wl1, wl2, rho0, rho1, rho2)
    for i in range(3):
        out[SN_RHO_DOT + i] = tmp[i] - cr[i]
    _canonical4(y[12], y[13], y[14], y[15], out, SN_Q_CL)
    _dcm(out, SN_Q_CL, rcl)
    w_li0, w_li1, w_li2 = wli0 / TU_S, wli1 / TU_S, wli2 / TU_S
    out[SN_W_LI], out[SN_W_LI + 1], out[SN_W_LI + 2] = w_li0, w_li1, w_li2
    _mv(rcl, w_li0, w_li1, w_li2, tmp, 0)
    for i in range(3):
        out[SN_W_CI + i] = y[16 + i]
        out[SN_W_CL + i] = y[16 + i] - tmp[i]
    _dcm(q_tl, 0, rtl)
    _mvt(rcl, rpc[0], rpc[1], rpc[2], tmp, 0)
    _mvt(rtl, rpt[0], rpt[1], rpt[2], tmp2, 0)
    for i in range(3):
        out[SN_RHO_PP + i] = out[SN_RHO + i] + tmp[i] - tmp2[i]
    wcl0, wcl1, wcl2 = out[SN_W_CL], out[SN_W_CL + 1], out[SN_W_CL + 2]
    xc = _cross(wcl0, wcl1, wcl2, rpc[0], rpc[1], rpc[2])
    xt = _cross(w_tl[0], w_tl[1], w_tl[2], rpt[0], rpt[1], rpt[2])
    _mvt(rcl, xc[0], xc[1], xc[2], tmp, 0)
    _mvt(rtl, xt[0], xt[1], xt[2], tmp2, 0)
    for i in range(3):
        out[SN_RHO_PP_DOT + i] = out[SN_RHO_DOT + i] + tmp[i] - tmp2[i]
    out[SN_RANGE] = math.sqrt(_dot(rho0, rho1, rho2, rho0, rho1, rho2))
    # q_c/t = canonical(conj(q_t/l) ⊗ q_c/l)
    aw, ax, ay, az = q_tl[0], -q_tl[1], -q_tl[2], -q_tl[3]
    bw, bx, by, bz = out[SN_Q_CL], out[SN_Q_CL + 1], out[SN_Q_CL + 2], out[SN_Q_CL + 3]
    _canonical4(aw * bw - ax * bx - ay * by - az * bz, aw * bx + bw * ax + ay * bz - az * by,
                aw * by + bw * ay + az * bx - ax * bz, aw * bz + bw * az + ax * by - ay * bx, out, SN_Q_CT)
    for i in range(3):
        out[SN_TR + i] = y[i]
        out[SN_TV + i] = y[3 + i]
        out[SN_CR + i] = y[i] + y[6 + i]
        out[SN_CV + i] = y[3 + i] + y[9 + i]
    out[SN_NU] = nu
    for i in range(3):
        for j in range(3):
            out[SN_C_LM + 3 * i + j] = c[i, j]


@njit(cache=True, nogil=True)
def row_geometry(q_cl: np.ndarray, rho: np.ndarray, q_ct: np.ndarray, out: np.ndarray) -> None:
    """The telemetry row's derived attitude terms (``world.telemetry_row``), in radians, into out[0:6].

    out[0:4] = canonical(q_c/l); out[4] = angle between body x and the line of sight to the target
    (``world.pointing_error_deg``); out[5] = rotation angle of q_c/t (``quaternion.angle``).
    """
    _canonical4(q_cl[0], q_cl[1], q_cl[2], q_cl[3], out, 0)
    q1, q2, q3, q4 = q_cl[0], q_cl[1], q_cl[2], q_cl[3]
    x0 = 1 - 2 * (q3 * q3 + q4 * q4)
    x1 = 2 * (q2 * q3 + q1 * q4)
    x2 = 2 * (q2 * q4 - q1 * q3)
    m = max(math.sqrt(_dot(rho[0], rho[1], rho[2], rho[0], rho[1], rho[2])), 1e-12)
    l0, l1, l2 = -rho[0] / m, -rho[1] / m, -rho[2] / m
    c0, c1, c2 = _cross(x0, x1, x2, l0, l1, l2)
    out[4] = math.atan2(math.sqrt(_dot(c0, c1, c2, c0, c1, c2)), _dot(x0, x1, x2, l0, l1, l2))
    _canonical4(q_ct[0], q_ct[1], q_ct[2], q_ct[3], out, 6)
    v1, v2, v3 = out[7], out[8], out[9]
    out[5] = 2.0 * math.atan2(math.sqrt(_dot(v1, v2, v3, v1, v2, v3)), out[6])


@njit(cache=True, nogil=True)
def _qmul(a0: float, a1: float, a2: float, a3: float, b0: float, b1: float, b2: float,
          b3: float) -> tuple[float, float, float, float]:
    return (a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3, a0 * b1 + b0 * a1 + a2 * b3 - a3 * b2,
            a0 * b2 + b0 * a2 + a3 * b1 - a1 * b3, a0 * b3 + b0 * a3 + a1 * b2 - a2 * b1)


@njit(cache=True, nogil=True)
def target_state(t: float, amp: np.ndarray, period: np.ndarray, phase: np.ndarray, out: np.ndarray) -> None:
    """``TargetLimitCycle.state``: out[0:4] = q_t/l, out[4:7] = ω_t/l (target axes)."""
    th0 = th1 = th2 = 0.0
    d0 = d1 = d2 = 0.0
    for i in range(3):
        if amp[i] == 0.0 or not math.isfinite(period[i]):
            continue
        f = (t / period[i] + phase[i] + 0.25) % 1.0
        if f < 0.5:
            val, slope = 4.0 * f - 1.0, 4.0
        else:
            val, slope = 3.0 - 4.0 * f, -4.0
        th = amp[i] * val
        thd = amp[i] * slope / period[i]
        if i == 0:
            th0, d0 = th, thd
        elif i == 1:
            th1, d1 = th, thd
        else:
            th2, d2 = th, thd
    qz = (math.cos(0.5 * th2), 0.0, 0.0, math.sin(0.5 * th2))
    qy = (math.cos(0.5 * th1), 0.0, math.sin(0.5 * th1), 0.0)
    qx = (math.cos(0.5 * th0), math.sin(0.5 * th0), 0.0, 0.0)
    a = _qmul(qz[0], qz[1], qz[2], qz[3], qy[0], qy[1], qy[2], qy[3])
    q = _qmul(a[0], a[1], a[2], a[3], qx[0], qx[1], qx[2], qx[3])
    _canonical4(q[0], q[1], q[2], q[3], out, 0)
    sx, cx, sy, cy = math.sin(th0), math.cos(th0), math.sin(th1), math.cos(th1)
    out[4] = d0 - d2 * sy
    out[5] = d1 * cx + d2 * cy * sx
    out[6] = -d1 * sx + d2 * cy * cx


@njit(cache=True, nogil=True)
def _from_rotvec(p0: float, p1: float, p2: float, out: np.ndarray, o: int) -> None:
    """``quaternion.from_rotvec`` into out[o:o+4]."""
    th = math.sqrt(_dot(p0, p1, p2, p0, p1, p2))
    if th < 1e-12:
        _canonical4(1.0, 0.5 * p0, 0.5 * p1, 0.5 * p2, out, o)
        return
    s = math.sin(0.5 * th) / th
    out[o], out[o + 1], out[o + 2], out[o + 3] = math.cos(0.5 * th), s * p0, s * p1, s * p2


@njit(cache=True, nogil=True)
def measurement(rho: np.ndarray, r: float, valid: bool, r_meas: float, a1: float, a2: float, th: float,
                rho_dot: np.ndarray, n_vel: np.ndarray, q_cl: np.ndarray, n_att: np.ndarray, w_ci: np.ndarray,
                n_rate: np.ndarray, wac: bool, q_ct: np.ndarray, axis: np.ndarray, u: float,
                out: np.ndarray) -> None:
    """``SensorSuite.measure`` after its random draws (taken by the caller, in the same order).

    out: [ρ̃ (3), ρ̃̇ (3), q̃_c/l (4), ω̃ (3), q̃_c/t (4), |ρ̃|]. ``th`` = hypot(a1, a2) (Python's).
    """
    if valid:
        d0, d1, d2 = rho[0] / r, rho[1] / r, rho[2] / r
        # thrusters.tilt(d, a1, a2): normal basis, then Rodrigues about k ⟂ d
        if abs(d0) < 0.9:
            e1 = _cross(d0, d1, d2, 1.0, 0.0, 0.0)
        else:
            e1 = _cross(d0, d1, d2, 0.0, 1.0, 0.0)
        n1 = math.sqrt(_dot(e1[0], e1[1], e1[2], e1[0], e1[1], e1[2]))
        e10, e11, e12 = e1[0] / n1, e1[1] / n1, e1[2] / n1
        e20, e21, e22 = _cross(d0, d1, d2, e10, e11, e12)
        if th == 0.0:
            l0, l1, l2 = d0, d1, d2
        else:
            k0, k1, k2 = (a1 * e10 + a2 * e20) / th, (a1 * e11 + a2 * e21) / th, (a1 * e12 + a2 * e22) / th
            c0, c1, c2 = _cross(k0, k1, k2, d0, d1, d2)
            ct, st = math.cos(th), math.sin(th)
            l0, l1, l2 = d0 * ct + c0 * st, d1 * ct + c1 * st, d2 * ct + c2 * st
        m = max(r_meas, 0.0)
        out[0], out[1], out[2] = m * l0, m * l1, m * l2
    else:
        out[0], out[1], out[2] = 0.0, 0.0, 0.0
    x0, x1, x2 = out[0] - rho[0], out[1] - rho[1], out[2] - rho[2]
    pos_err = math.sqrt(_dot(x0, x1, x2, x0, x1, x2))
    for i in range(3):
        out[3 + i] = rho_dot[i] + pos_err * n_vel[i]
    _from_rotvec(n_att[0], n_att[1], n_att[2], out, 13)        # dq (out[13:17] is scratch until q̃_c/t)
    dw, dx, dy, dz = out[13], out[14], out[15], out[16]
    q = _qmul(q_cl[0], q_cl[1], q_cl[2], q_cl[3], dw, dx, dy, dz)
    _canonical4(q[0], q[1], q[2], q[3], out, 6)
    _canonical4(dw, dx, dy, dz, out, 13)                      # quaternion.angle(dq)
    v1, v2, v3 = out[14], out[15], out[16]
    att_err = 2.0 * math.atan2(math.sqrt(_dot(v1, v2, v3, v1, v2, v3)), out[13])
    for i in range(3):
        out[10 + i] = w_ci[i] + att_err * n_rate[i]
    if wac:
        na = math.sqrt(_dot(axis[0], axis[1], axis[2], axis[0], axis[1], axis[2]))
        b0, b1, b2 = axis[0] / na, axis[1] / na, axis[2] / na
        _from_rotvec(b0 * u, b1 * u, b2 * u, out, 13)
        q = _qmul(q_ct[0], q_ct[1], q_ct[2], q_ct[3], out[13], out[14], out[15], out[16])
        _canonical4(q[0], q[1], q[2], q[3], out, 13)
    else:
        out[13], out[14], out[15], out[16] = 1.0, 0.0, 0.0, 0.0
    out[17] = math.sqrt(_dot(out[0], out[1], out[2], out[0], out[1], out[2]))


@njit(cache=True, nogil=True)
def to_state(t: float, z: np.ndarray, p: np.ndarray, y: np.ndarray) -> None:
    """``SegmentDynamics.to_state`` for a segment with a transient: the physical state y from z at t."""
    for i in range(N_STATE):
        y[i] = z[i]
    tc = p[SEG_TC]
    tau = t - p[SEG_TA]
    phi = -tc * math.expm1(-tau / tc)
    psi = tc * (tau - phi)
    k0, k1, k2 = p[SEG_K], p[SEG_K + 1], p[SEG_K + 2]
    kn = math.sqrt(_dot(k0, k1, k2, k0, k1, k2))          # np.linalg.norm, as in the Python spelling
    s = math.sin(0.5 * kn * psi) / kn if kn > 0.0 else 0.0
    q = _qmul(z[12], z[13], z[14], z[15], math.cos(0.5 * kn * psi), k0 * s, k1 * s, k2 * s)
    y[12], y[13], y[14], y[15] = q[0], q[1], q[2], q[3]
    y[16], y[17], y[18] = z[16] + k0 * phi, z[17] + k1 * phi, z[18] + k2 * phi
    # C_LM from the (SI) target position and velocity: lvlh.dcm_lm
    r0, r1, r2, v0, v1, v2 = z[0], z[1], z[2], z[3], z[4], z[5]
    h0, h1, h2 = _cross(r0, r1, r2, v0, v1, v2)
    nr = math.sqrt(_dot(r0, r1, r2, r0, r1, r2))
    nh = math.sqrt(_dot(h0, h1, h2, h0, h1, h2))
    kk0, kk1, kk2 = -r0 / nr, -r1 / nr, -r2 / nr
    j0, j1, j2 = -h0 / nh, -h1 / nh, -h2 / nh
    i0, i1, i2 = _cross(j0, j1, j2, kk0, kk1, kk2)
    c = np.empty((3, 3))
    c[0, 0], c[0, 1], c[0, 2] = i0, i1, i2
    c[1, 0], c[1, 1], c[1, 2] = j0, j1, j2
    c[2, 0], c[2, 1], c[2, 2] = kk0, kk1, kk2
    m = np.empty((3, 3))
    _dcm(y, 12, m)
    tmp = np.empty(6)
    _mvt(m, p[SEG_F], p[SEG_F + 1], p[SEG_F + 2], tmp, 0)   # dcm(q).T @ f
    _mvt(c, tmp[0], tmp[1], tmp[2], tmp, 3)                 # C_LM.T @ (...)
    for i in range(3):
        y[9 + i] = z[9 + i] + phi * tmp[3 + i]
