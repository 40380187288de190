/// @file gx_truth.c
/// The truth's kernels (gx_kernels.h): segment right-hand side, DOP853 step loop, state map, target
/// attitude and snapshot. Each is its Python reference spelled operation for operation; keep them so.
#include "gx_kernels.h"

#include <math.h>

#include "gx_vec.h"

#define KEPLER_MAX_ITER 30

static const int32_t LAYOUT[] = {
    GXK_SEG_SIZE, GXK_N_STATE, GXK_WORK_ROWS, GXK_SN_SIZE,
    GXK_SEG_TA, GXK_SEG_TC, GXK_SEG_TRANSIENT, GXK_SEG_KN, GXK_SEG_INV_KN, GXK_SEG_K, GXK_SEG_F, GXK_SEG_FA,
    GXK_SEG_NA, GXK_SEG_I, GXK_SEG_J, GXK_SEG_MU, GXK_SEG_ECC, GXK_SEG_NU0, GXK_SEG_M0, GXK_SEG_P, GXK_SEG_P15,
    GXK_SEG_P3, GXK_SEG_SQRTP, GXK_SEG_BETA, GXK_SEG_DU, GXK_SEG_VU, GXK_SEG_TU, GXK_SEG_AU, GXK_SEG_INV_DU,
    GXK_SEG_INV_VU, GXK_SEG_INV_TU, GXK_SEG_TU2, GXK_SEG_R_MOON,
    GXK_SN_RANGE, GXK_SN_RHO, GXK_SN_RHO_DOT, GXK_SN_Q_CL, GXK_SN_W_CI, GXK_SN_W_CL, GXK_SN_Q_CT, GXK_SN_RHO_PP,
    GXK_SN_RHO_PP_DOT, GXK_SN_TR, GXK_SN_TV, GXK_SN_CR, GXK_SN_CV, GXK_SN_NU, GXK_SN_C_LM, GXK_SN_W_LI,
    GXK_SN_W_LI_DOT, GXK_SN_R_L, GXK_SN_R_EM_L,
    GXK_MEAS_IN, GXK_ROW_IN, GXK_PULSE_COLS,
};

size_t gxk_layout(int32_t *out, size_t n) {
    const size_t count = sizeof LAYOUT / sizeof LAYOUT[0];
    for (size_t i = 0; i < count && i < n; i++) {
        out[i] = LAYOUT[i];
    }
    return count;
}

void gxk_set_segment(double *p, double t_a, double tc, int transient, const double k[3], const double f[3],
                     const double force_a[3], const double torque_a[3], double inv_mass) {
    const double kn = sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
    p[GXK_SEG_TA] = t_a;
    p[GXK_SEG_TC] = tc;
    p[GXK_SEG_TRANSIENT] = transient ? 1.0 : 0.0;
    p[GXK_SEG_KN] = kn;
    p[GXK_SEG_INV_KN] = kn > 0.0 ? 1.0 / kn : 0.0;
    for (int i = 0; i < 3; i++) {
        p[GXK_SEG_K + i] = k[i];
        p[GXK_SEG_F + i] = f[i];
        p[GXK_SEG_FA + i] = force_a[i] * inv_mass;
        p[GXK_SEG_NA + i] = torque_a[i];
    }
}

int gxk_segment_coefficients(const double *pulses, int32_t n, int32_t n_thrusters, double a, double b, double tc,
                             double *out) {
    double *f_a = out, *f_b = out + 3, *n_a = out + 6, *n_b = out + 9;
    double *ma = out + 12, *mb = out + 12 + n_thrusters;
    for (int32_t i = 0; i < 12 + 2 * n_thrusters; i++) {
        out[i] = 0.0;
    }
    const double m = 0.5 * (a + b);
    for (int32_t k = 0; k < n; k++) {
        const double *p = pulses + (size_t)k * GXK_PULSE_COLS;
        const double t_start = p[1], t_end = p[2], mag = p[3];
        const double *d = p + 4, *lev = p + 7;
        double ca, cb;
        if (m < t_start) {
            continue;
        }
        if (tc == 0.0) {
            if (!(m < t_end)) {
                continue;
            }
            ca = mag;
            cb = 0.0;
        } else if (m < t_end) {
            ca = mag;
            cb = -mag * exp(-(a - t_start) / tc);
        } else {
            ca = 0.0;
            cb = mag * (exp(-(a - t_end) / tc) - exp(-(a - t_start) / tc));
        }
        for (int i = 0; i < 3; i++) {
            f_a[i] += ca * d[i];
            f_b[i] += cb * d[i];
            n_a[i] += ca * lev[i];
            n_b[i] += cb * lev[i];
        }
        const double j = p[0];
        if (!(j >= 0.0 && j < (double)n_thrusters)) {
            return -1;
        }
        ma[(int32_t)j] += ca;
        mb[(int32_t)j] += cb;
    }
    return 0;
}

/// MoonOrbit.scalars at t (TU): ν, ν̇, ν̈, ν⃛, r_em, ṙ_em.
static void moon_scalars(double t, const double *p, double out[6]) {
    const double e = p[GXK_SEG_ECC];
    double nu;
    if (e == 0.0) {
        nu = p[GXK_SEG_NU0] + t;
    } else {
        const double m = p[GXK_SEG_M0] + t;
        double big_e = m + e * sin(m);
        for (int i = 0; i < KEPLER_MAX_ITER; i++) {
            const double f = big_e - e * sin(big_e) - m;
            const double d = f / (1.0 - e * cos(big_e));
            big_e -= d;
            if (fabs(d) < 1e-15 * gxv_max(1.0, fabs(big_e))) {
                break;
            }
        }
        const double beta = p[GXK_SEG_BETA];
        nu = big_e + 2.0 * atan2(beta * sin(big_e), 1.0 - beta * cos(big_e));
    }
    const double s = sin(nu);
    const double c = cos(nu);
    const double k = 1.0 + e * c;
    const double k3 = pow(k, 3.0);
    const double p3 = p[GXK_SEG_P3];
    const double nu_dot = k * k / p[GXK_SEG_P15];
    out[0] = nu;
    out[1] = nu_dot;
    out[2] = -2.0 * e * s * k3 / p3;
    out[3] = -2.0 * e * (c * k3 - 3.0 * e * s * s * k * k) / p3 * nu_dot;
    out[4] = p[GXK_SEG_P] / k;
    out[5] = e * s / p[GXK_SEG_SQRTP];
}

/// (x+δ)/|x+δ|³ - x/|x|³ without cancellation (er3bp.kepler_diff).
static void kepler_diff(double x0, double x1, double x2, double d0, double d1, double d2, double out[3]) {
    const double xx = x0 * x0 + x1 * x1 + x2 * x2;
    const double q = (2.0 * (x0 * d0 + x1 * d1 + x2 * d2) + (d0 * d0 + d1 * d1 + d2 * d2)) / xx;
    const double s3 = pow(1.0 + q, 1.5);
    const double f = q * (3.0 + 3.0 * q + q * q) / (1.0 + s3);
    const double y0 = x0 + d0;
    const double y1 = x1 + d1;
    const double y2 = x2 + d2;
    const double yy = y0 * y0 + y1 * y1 + y2 * y2;
    const double k = 1.0 / (yy * sqrt(yy));
    out[0] = (d0 - x0 * f) * k;
    out[1] = (d1 - x1 * f) * k;
    out[2] = (d2 - x2 * f) * k;
}

void gxk_rhs(double t, const double *z, double *out, const double *p) {
    const double rx = z[0], ry = z[1], rz = z[2], vx = z[3], vy = z[4], vz = z[5];
    const double dx = z[6], dy = z[7], dz = z[8], px = z[9], py = z[10], pz = z[11];
    const double s1 = z[12], s2 = z[13], s3 = z[14], s4 = z[15], ux = z[16], uy = z[17], uz = z[18];
    const double inv_du = p[GXK_SEG_INV_DU], inv_vu = p[GXK_SEG_INV_VU], inv_tu = p[GXK_SEG_INV_TU];
    const double au = p[GXK_SEG_AU];
    double ms[6];
    moon_scalars(t * inv_tu, p, ms);
    const double w = ms[1], wd = ms[2], r_em = ms[4];
    const double w2 = w * w;
    const double mu = p[GXK_SEG_MU];
    const double mu1 = 1.0 - mu;
    const int transient = p[GXK_SEG_TRANSIENT] != 0.0;
    const double k0 = p[GXK_SEG_K], k1 = p[GXK_SEG_K + 1], k2 = p[GXK_SEG_K + 2];
    double phi = 0.0;
    double e0 = 0.0, e1 = 0.0, e2 = 0.0, e3 = 0.0;
    double q1, q2, q3, q4, wx, wy, wz;
    if (transient) {
        const double tc = p[GXK_SEG_TC];
        const double tau = t - p[GXK_SEG_TA];
        phi = -tc * expm1(-tau / tc);
        const double half = 0.5 * p[GXK_SEG_KN] * tc * (tau - phi);
        e0 = cos(half);
        const double sk = sin(half) * p[GXK_SEG_INV_KN];
        e1 = k0 * sk;
        e2 = k1 * sk;
        e3 = k2 * sk;
        q1 = s1 * e0 - s2 * e1 - s3 * e2 - s4 * e3;
        q2 = s1 * e1 + e0 * s2 + s3 * e3 - s4 * e2;
        q3 = s1 * e2 + e0 * s3 + s4 * e1 - s2 * e3;
        q4 = s1 * e3 + e0 * s4 + s2 * e2 - s3 * e1;
        wx = ux + k0 * phi;
        wy = uy + k1 * phi;
        wz = uz + k2 * phi;
    } else {
        q1 = s1;
        q2 = s2;
        q3 = s3;
        q4 = s4;
        wx = ux;
        wy = uy;
        wz = uz;
    }
    const double x0 = rx * inv_du, x1 = ry * inv_du, x2 = rz * inv_du;
    const double v0 = vx * inv_vu, v1 = vy * inv_vu, v2 = vz * inv_vu;
    const double d0 = dx * inv_du, d1 = dy * inv_du, d2 = dz * inv_du;
    const double rr = x0 * x0 + x1 * x1 + x2 * x2;
    const double rn = sqrt(rr);
    const double km = mu / (rr * rn);
    const double p0 = x0 - r_em;
    const double pp = p0 * p0 + x1 * x1 + x2 * x2;
    const double ke = mu1 / (pp * sqrt(pp));
    const double a0 = -km * x0 - ke * p0 - mu1 / (r_em * r_em) + 2.0 * w * v1 + wd * x1 + w2 * x0;
    const double a1 = -km * x1 - ke * x1 - 2.0 * w * v0 - wd * x0 + w2 * x1;
    const double a2 = -km * x2 - ke * x2;
    const double c0 = x1 * v2 - x2 * v1, c1 = x2 * v0 - x0 * v2, c2 = x0 * v1 - x1 * v0;
    const double hn = sqrt(c0 * c0 + c1 * c1 + c2 * c2);
    const double kx = -x0 / rn, ky = -x1 / rn, kz = -x2 / rn;
    const double jx = -c0 / hn, jy = -c1 / hn, jz = -c2 / hn;
    const double ix = jy * kz - jz * ky, iy = jz * kx - jx * kz, iz = jx * ky - jy * kx;
    const double wl0 = iz * w * inv_tu;
    const double wl1 = (-hn / rr + jz * w) * inv_tu;
    const double wl2 = (-rn / hn * (c0 * a0 + c1 * a1 + c2 * a2) / hn + kz * w) * inv_tu;
    const double r00 = 1.0 - 2.0 * (q3 * q3 + q4 * q4);
    const double r01 = 2.0 * (q2 * q3 + q1 * q4);
    const double r02 = 2.0 * (q2 * q4 - q1 * q3);
    const double r10 = 2.0 * (q2 * q3 - q1 * q4);
    const double r11 = 1.0 - 2.0 * (q2 * q2 + q4 * q4);
    const double r12 = 2.0 * (q3 * q4 + q1 * q2);
    const double r20 = 2.0 * (q2 * q4 + q1 * q3);
    const double r21 = 2.0 * (q3 * q4 - q1 * q2);
    const double r22 = 1.0 - 2.0 * (q2 * q2 + q3 * q3);
    double o0 = wx - (r00 * wl0 + r01 * wl1 + r02 * wl2);
    double o1 = wy - (r10 * wl0 + r11 * wl1 + r12 * wl2);
    double o2 = wz - (r20 * wl0 + r21 * wl1 + r22 * wl2);
    const double fa0 = p[GXK_SEG_FA], fa1 = p[GXK_SEG_FA + 1], fa2 = p[GXK_SEG_FA + 2];
    const double fl0 = r00 * fa0 + r10 * fa1 + r20 * fa2;
    const double fl1 = r01 * fa0 + r11 * fa1 + r21 * fa2;
    const double fl2 = r02 * fa0 + r12 * fa1 + r22 * fa2;
    double t0 = ix * fl0 + jx * fl1 + kx * fl2;
    double t1 = iy * fl0 + jy * fl1 + ky * fl2;
    double t2 = iz * fl0 + jz * fl1 + kz * fl2;
    double ddx, ddy, ddz;
    if (transient) {
        const double g0b = p[GXK_SEG_F], g1b = p[GXK_SEG_F + 1], g2b = p[GXK_SEG_F + 2];
        const double gl0 = r00 * g0b + r10 * g1b + r20 * g2b;
        const double gl1 = r01 * g0b + r11 * g1b + r21 * g2b;
        const double gl2 = r02 * g0b + r12 * g1b + r22 * g2b;
        const double gm0 = ix * gl0 + jx * gl1 + kx * gl2;
        const double gm1 = iy * gl0 + jy * gl1 + ky * gl2;
        const double gm2 = iz * gl0 + jz * gl1 + kz * gl2;
        const double wq0 = r00 * wx + r10 * wy + r20 * wz;
        const double wq1 = r01 * wx + r11 * wy + r21 * wz;
        const double wq2 = r02 * wx + r12 * wy + r22 * wz;
        const double wm0 = ix * wq0 + jx * wq1 + kx * wq2;
        const double wm1 = iy * wq0 + jy * wq1 + ky * wq2;
        const double wm2 = iz * wq0 + jz * wq1 + kz * wq2 - w * inv_tu;
        ddx = px + phi * gm0;
        ddy = py + phi * gm1;
        ddz = pz + phi * gm2;
        t0 -= phi * (wm1 * gm2 - wm2 * gm1);
        t1 -= phi * (wm2 * gm0 - wm0 * gm2);
        t2 -= phi * (wm0 * gm1 - wm1 * gm0);
        const double u0 = o0 - k0 * phi, u1 = o1 - k1 * phi, u2 = o2 - k2 * phi;
        const double cc0 = e2 * u2 - e3 * u1, cc1 = e3 * u0 - e1 * u2, cc2 = e1 * u1 - e2 * u0;
        o0 = u0 + 2.0 * (e0 * cc0 + e2 * cc2 - e3 * cc1);
        o1 = u1 + 2.0 * (e0 * cc1 + e3 * cc0 - e1 * cc2);
        o2 = u2 + 2.0 * (e0 * cc2 + e1 * cc1 - e2 * cc0);
    } else {
        ddx = px;
        ddy = py;
        ddz = pz;
    }
    const double ev0 = ddx * inv_vu, ev1 = ddy * inv_vu;
    double g[3], h[3];
    kepler_diff(x0, x1, x2, d0, d1, d2, g);
    kepler_diff(p0, x1, x2, d0, d1, d2, h);
    const double b0 = -mu * g[0] - mu1 * h[0] + 2.0 * w * ev1 + wd * d1 + w2 * d0;
    const double b1 = -mu * g[1] - mu1 * h[1] - 2.0 * w * ev0 - wd * d0 + w2 * d1;
    const double b2 = -mu * g[2] - mu1 * h[2];
    const double *in = p + GXK_SEG_I;
    const double l0 = in[0] * wx + in[1] * wy + in[2] * wz;
    const double l1 = in[3] * wx + in[4] * wy + in[5] * wz;
    const double l2 = in[6] * wx + in[7] * wy + in[8] * wz;
    const double m0 = p[GXK_SEG_NA] - (wy * l2 - wz * l1);
    const double m1 = p[GXK_SEG_NA + 1] - (wz * l0 - wx * l2);
    const double m2 = p[GXK_SEG_NA + 2] - (wx * l1 - wy * l0);
    out[0] = vx;
    out[1] = vy;
    out[2] = vz;
    out[3] = a0 * au;
    out[4] = a1 * au;
    out[5] = a2 * au;
    out[6] = ddx;
    out[7] = ddy;
    out[8] = ddz;
    out[9] = b0 * au + t0;
    out[10] = b1 * au + t1;
    out[11] = b2 * au + t2;
    out[12] = 0.5 * (-s2 * o0 - s3 * o1 - s4 * o2);
    out[13] = 0.5 * (s1 * o0 + s3 * o2 - s4 * o1);
    out[14] = 0.5 * (s1 * o1 + s4 * o0 - s2 * o2);
    out[15] = 0.5 * (s1 * o2 + s2 * o1 - s3 * o0);
    const double *j = p + GXK_SEG_J;
    out[16] = j[0] * m0 + j[1] * m1 + j[2] * m2;
    out[17] = j[3] * m0 + j[4] * m1 + j[5] * m2;
    out[18] = j[6] * m0 + j[7] * m1 + j[8] * m2;
}

/// The right-hand side of the scaled state zs = z / ATOL (Truth._segment's scipy `scaled`).
static void scaled(double t, const double *zs, double *out, const double *p, const double *atol,
                   const double *inv_atol, double *z) {
    for (int i = 0; i < GXK_N_STATE; i++) {
        z[i] = zs[i] * atol[i];
    }
    gxk_rhs(t, z, out, p);
    for (int i = 0; i < GXK_N_STATE; i++) {
        out[i] = out[i] * inv_atol[i];
    }
}

/// The impact functions (|r_c| - R_moon, |r_t| - R_moon) of a physical state.
static void impact_g(const double *z, double r_moon, double g[2]) {
    const double cx = z[0] + z[6], cy = z[1] + z[7], cz = z[2] + z[8];
    g[0] = sqrt(cx * cx + cy * cy + cz * cz) - r_moon;
    g[1] = sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]) - r_moon;
}

static int crossed(const double g_last[2], const double g[2]) {
    return (g_last[0] >= 0.0 && g[0] <= 0.0) || (g_last[1] >= 0.0 && g[1] <= 0.0);
}

// DOP853 coefficients (Hairer, Nørsett & Wanner; the values scipy's dop853 uses).
#define C2 0.526001519587677318785587544488e-01
#define C3 0.789002279381515978178381316732e-01
#define C4 0.118350341907227396726757197510e+00
#define C5 0.281649658092772603273242802490e+00
#define C6 0.333333333333333333333333333333e+00
#define C7 0.25e+00
#define C8 0.307692307692307692307692307692e+00
#define C9 0.651282051282051282051282051282e+00
#define C10 0.6e+00
#define C11 0.857142857142857142857142857142e+00
#define B1 5.42937341165687622380535766363e-2
#define B6 4.45031289275240888144113950566e0
#define B7 1.89151789931450038304281599044e0
#define B8 (-5.8012039600105847814672114227e0)
#define B9 3.1116436695781989440891606237e-1
#define B10 (-1.52160949662516078556178806805e-1)
#define B11 2.01365400804030348374776537501e-1
#define B12 4.47106157277725905176885569043e-2
#define BHH1 0.244094488188976377952755905512e+00
#define BHH2 0.733846688281611857341361741547e+00
#define BHH3 0.220588235294117647058823529412e-01
#define ER1 0.1312004499419488073250102996e-01
#define ER6 (-0.1225156446376204440720569753e+01)
#define ER7 (-0.4957589496572501915214079952e+00)
#define ER8 0.1664377182454986536961530415e+01
#define ER9 (-0.3503288487499736816886487290e+00)
#define ER10 0.3341791187130174790297318841e+00
#define ER11 0.8192320648511571246570742613e-01
#define ER12 (-0.2235530786388629525884427845e-01)
#define A21 5.26001519587677318785587544488e-2
#define A31 1.97250569845378994544595329183e-2
#define A32 5.91751709536136983633785987549e-2
#define A41 2.95875854768068491816892993775e-2
#define A43 8.87627564304205475450678981324e-2
#define A51 2.41365134159266685502369798665e-1
#define A53 (-8.84549479328286085344864962717e-1)
#define A54 9.24834003261792003115737966543e-1
#define A61 3.7037037037037037037037037037e-2
#define A64 1.70828608729473871279604482173e-1
#define A65 1.25467687566822425016691814123e-1
#define A71 3.7109375e-2
#define A74 1.70252211019544039314978060272e-1
#define A75 6.02165389804559606850219397283e-2
#define A76 (-1.7578125e-2)
#define A81 3.70920001185047927108779319836e-2
#define A84 1.70383925712239993810214054705e-1
#define A85 1.07262030446373284651809199168e-1
#define A86 (-1.53194377486244017527936158236e-2)
#define A87 8.27378916381402288758473766002e-3
#define A91 6.24110958716075717114429577812e-1
#define A94 (-3.36089262944694129406857109825e0)
#define A95 (-8.68219346841726006818189891453e-1)
#define A96 2.75920996994467083049415600797e1
#define A97 2.01540675504778934086186788979e1
#define A98 (-4.34898841810699588477366255144e1)
#define A101 4.77662536438264365890433908527e-1
#define A104 (-2.48811461997166764192642586468e0)
#define A105 (-5.90290826836842996371446475743e-1)
#define A106 2.12300514481811942347288949897e1
#define A107 1.52792336328824235832596922938e1
#define A108 (-3.32882109689848629194453265587e1)
#define A109 (-2.03312017085086261358222928593e-2)
#define A111 (-9.3714243008598732571704021658e-1)
#define A114 5.18637242884406370830023853209e0
#define A115 1.09143734899672957818500254654e0
#define A116 (-8.14978701074692612513997267357e0)
#define A117 (-1.85200656599969598641566180701e1)
#define A118 2.27394870993505042818970056734e1
#define A119 2.49360555267965238987089396762e0
#define A1110 (-3.0467644718982195003823669022e0)
#define A121 2.27331014751653820792359768449e0
#define A124 (-1.05344954667372501984066689879e1)
#define A125 (-2.00087205822486249909675718444e0)
#define A126 (-1.79589318631187989172765950534e1)
#define A127 2.79488845294199600508499808837e1
#define A128 (-2.85899827713502369474065508674e0)
#define A129 (-8.87285693353062954433549289258e0)
#define A1210 1.23605671757943030647266201528e1
#define A1211 6.43392746015763530355970484046e-1

#define UROUND 2.220446049250313e-16
#define SAFE 0.9      // scipy ode("dop853") defaults: safety, fac1 (dfactor), fac2 (ifactor), nstiff
#define FAC1 0.3
#define FAC2 6.0
#define NSTIFF 1000

int gxk_integrate(double a, double b, double *y, double h, double hmax, double rtol, int64_t nmax,
                  const double *p, const double *atol, const double *inv_atol, double *work, double *last_z,
                  double *t_last) {
    enum { N = GXK_N_STATE };
    double *zs = work, *k1 = work + N, *k2 = work + 2 * N, *k3 = work + 3 * N, *k4 = work + 4 * N;
    double *k5 = work + 5 * N, *k6 = work + 6 * N, *k7 = work + 7 * N, *k8 = work + 8 * N;
    double *k9 = work + 9 * N, *k10 = work + 10 * N, *y1 = work + 11 * N, *zt = work + 12 * N;
    const double r_moon = p[GXK_SEG_R_MOON];
    for (int i = 0; i < N; i++) {
        zs[i] = y[i] * inv_atol[i];
    }
    double g_last[2], g[2];
    impact_g(y, r_moon, g_last);
    *t_last = a;
    double x = a;
    const double xend = b;
    if (hmax <= 0.0) {
        hmax = xend - x;
    }
    const double expo1 = 1.25e-1;
    const double facc1 = 1.0 / FAC1;
    const double facc2 = 1.0 / FAC2;
    const double posneg = copysign(1.0, xend - x);
    const double atoli = 1.0;
    const double rtoli = rtol;
    double hlamb = 0.0;
    int iasti = 0;
    int nonsti = 0;
    int reject = 0;
    int last = 0;
    int64_t nstep = 0;
    int64_t naccept = 0;
    scaled(x, zs, k1, p, atol, inv_atol, zt);
    hmax = fabs(hmax);
    // solout at the initial point (as scipy calls it), then after every accepted step
    for (int i = 0; i < N; i++) {
        zt[i] = zs[i] * atol[i];
    }
    impact_g(zt, r_moon, g);
    if (crossed(g_last, g)) {
        for (int i = 0; i < N; i++) {
            last_z[i] = y[i];
        }
        return GXK_CROSSED;
    }
    *t_last = x;
    g_last[0] = g[0];
    g_last[1] = g[1];
    for (int i = 0; i < N; i++) {
        last_z[i] = zt[i];
    }
    for (;;) {  // bounded: nstep <= nmax + 1
        if (nstep > nmax) {
            *t_last = x;
            return GXK_TOO_MANY_STEPS;
        }
        if (0.1 * fabs(h) <= fabs(x) * UROUND) {
            *t_last = x;
            return GXK_STEP_TOO_SMALL;
        }
        if ((x + (1.01 * h) - xend) * posneg > 0.0) {
            h = xend - x;
            last = 1;
        }
        nstep++;
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * A21 * k1[i];
        }
        scaled(x + C2 * h, y1, k2, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        scaled(x + C3 * h, y1, k3, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A41 * k1[i] + A43 * k3[i]);
        }
        scaled(x + C4 * h, y1, k4, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A51 * k1[i] + A53 * k3[i] + A54 * k4[i]);
        }
        scaled(x + C5 * h, y1, k5, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A61 * k1[i] + A64 * k4[i] + A65 * k5[i]);
        }
        scaled(x + C6 * h, y1, k6, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A71 * k1[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        scaled(x + C7 * h, y1, k7, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A81 * k1[i] + A84 * k4[i] + A85 * k5[i] + A86 * k6[i] + A87 * k7[i]);
        }
        scaled(x + C8 * h, y1, k8, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A91 * k1[i] + A94 * k4[i] + A95 * k5[i] + A96 * k6[i] + A97 * k7[i] + A98 * k8[i]);
        }
        scaled(x + C9 * h, y1, k9, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A101 * k1[i] + A104 * k4[i] + A105 * k5[i] + A106 * k6[i] + A107 * k7[i]
                                 + A108 * k8[i] + A109 * k9[i]);
        }
        scaled(x + C10 * h, y1, k10, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A111 * k1[i] + A114 * k4[i] + A115 * k5[i] + A116 * k6[i] + A117 * k7[i]
                                 + A118 * k8[i] + A119 * k9[i] + A1110 * k10[i]);
        }
        scaled(x + C11 * h, y1, k2, p, atol, inv_atol, zt);
        const double xph = x + h;
        for (int i = 0; i < N; i++) {
            y1[i] = zs[i] + h * (A121 * k1[i] + A124 * k4[i] + A125 * k5[i] + A126 * k6[i] + A127 * k7[i]
                                 + A128 * k8[i] + A129 * k9[i] + A1210 * k10[i] + A1211 * k2[i]);
        }
        scaled(xph, y1, k3, p, atol, inv_atol, zt);
        for (int i = 0; i < N; i++) {
            k4[i] = B1 * k1[i] + B6 * k6[i] + B7 * k7[i] + B8 * k8[i] + B9 * k9[i] + B10 * k10[i] + B11 * k2[i]
                    + B12 * k3[i];
            k5[i] = zs[i] + h * k4[i];
        }
        double err = 0.0;
        double err2 = 0.0;
        for (int i = 0; i < N; i++) {
            const double sk = atoli + rtoli * gxv_max(fabs(zs[i]), fabs(k5[i]));
            double erri = k4[i] - BHH1 * k1[i] - BHH2 * k9[i] - BHH3 * k3[i];
            double q = erri / sk;
            err2 = err2 + q * q;
            erri = ER1 * k1[i] + ER6 * k6[i] + ER7 * k7[i] + ER8 * k8[i] + ER9 * k9[i] + ER10 * k10[i]
                   + ER11 * k2[i] + ER12 * k3[i];
            q = erri / sk;
            err = err + q * q;
        }
        double deno = err + 0.01 * err2;
        if (deno <= 0.0) {
            deno = 1.0;
        }
        err = fabs(h) * err * sqrt(1.0 / ((double)N * deno));
        const double fac11 = pow(err, expo1);
        double fac = fac11 / 1.0;  // / facold**beta with beta = 0
        fac = gxv_max(facc2, gxv_min(facc1, fac / SAFE));
        double hnew = h / fac;
        if (err <= 1.0) {
            naccept++;
            scaled(xph, k5, k4, p, atol, inv_atol, zt);
            if (naccept % NSTIFF == 0 || iasti > 0) {
                double stnum = 0.0;
                double stden = 0.0;
                for (int i = 0; i < N; i++) {
                    const double d1 = k4[i] - k3[i];
                    const double d2 = k5[i] - y1[i];
                    stnum = stnum + d1 * d1;
                    stden = stden + d2 * d2;
                }
                if (stden > 0.0) {
                    hlamb = fabs(h) * sqrt(stnum / stden);
                }
                if (hlamb > 6.1) {
                    nonsti = 0;
                    iasti++;
                    if (iasti == 15) {
                        *t_last = x;
                        return GXK_STIFF;
                    }
                } else {
                    nonsti++;
                    if (nonsti == 6) {
                        iasti = 0;
                    }
                }
            }
            for (int i = 0; i < N; i++) {
                k1[i] = k4[i];
                zs[i] = k5[i];
            }
            x = xph;
            for (int i = 0; i < N; i++) {
                zt[i] = zs[i] * atol[i];
            }
            impact_g(zt, r_moon, g);
            if (crossed(g_last, g)) {
                return GXK_CROSSED;  // *t_last, last_z: the start of this step
            }
            *t_last = x;
            g_last[0] = g[0];
            g_last[1] = g[1];
            for (int i = 0; i < N; i++) {
                last_z[i] = zt[i];
            }
            if (last) {
                for (int i = 0; i < N; i++) {
                    y[i] = zt[i];
                }
                *t_last = b;
                return GXK_DONE;
            }
            if (fabs(hnew) > hmax) {
                hnew = posneg * hmax;
            }
            if (reject) {
                hnew = posneg * gxv_min(fabs(hnew), fabs(h));
            }
            reject = 0;
        } else {
            hnew = h / gxv_min(facc1, facc1 / SAFE);
            reject = 1;
            last = 0;
        }
        h = hnew;
    }
}

/// lvlh.dcm_lm: C_LM (row-major) from the position r and h = r × v, rows i = j × k, j = -h/|h|, k = -r/|r|.
static void dcm_lm(double r0, double r1, double r2, const double h[3], double c[9]) {
    const double nr = sqrt(gxv_dot(r0, r1, r2, r0, r1, r2));
    const double nh = sqrt(gxv_dot(h[0], h[1], h[2], h[0], h[1], h[2]));
    c[6] = -r0 / nr;
    c[7] = -r1 / nr;
    c[8] = -r2 / nr;
    c[3] = -h[0] / nh;
    c[4] = -h[1] / nh;
    c[5] = -h[2] / nh;
    gxv_cross(c[3], c[4], c[5], c[6], c[7], c[8], c);
}

void gxk_to_state(double t, const double *z, const double *p, double *y) {
    for (int i = 0; i < GXK_N_STATE; i++) {
        y[i] = z[i];
    }
    const double tc = p[GXK_SEG_TC];
    const double tau = t - p[GXK_SEG_TA];
    const double phi = -tc * expm1(-tau / tc);
    const double psi = tc * (tau - phi);
    const double k0 = p[GXK_SEG_K], k1 = p[GXK_SEG_K + 1], k2 = p[GXK_SEG_K + 2];
    const double kn = sqrt(gxv_dot(k0, k1, k2, k0, k1, k2));  // np.linalg.norm, as in the Python spelling
    const double s = kn > 0.0 ? sin(0.5 * kn * psi) / kn : 0.0;
    double q[4];
    gxv_qmul(z[12], z[13], z[14], z[15], cos(0.5 * kn * psi), k0 * s, k1 * s, k2 * s, q);
    for (int i = 0; i < 4; i++) {
        y[12 + i] = q[i];
    }
    y[16] = z[16] + k0 * phi;
    y[17] = z[17] + k1 * phi;
    y[18] = z[18] + k2 * phi;
    // C_LM from the (SI) target position and velocity
    double hv[3], c[9], m[9], tmp[3], tmp2[3];
    gxv_cross(z[0], z[1], z[2], z[3], z[4], z[5], hv);
    dcm_lm(z[0], z[1], z[2], hv, c);
    gxv_dcm(y + 12, m);
    gxv_mtv(m, p[GXK_SEG_F], p[GXK_SEG_F + 1], p[GXK_SEG_F + 2], tmp);  // dcm(q).T @ f
    gxv_mtv(c, tmp[0], tmp[1], tmp[2], tmp2);                           // C_LM.T @ (...)
    for (int i = 0; i < 3; i++) {
        y[9 + i] = z[9 + i] + phi * tmp2[i];
    }
}

/// Python's float x % 1.0 (the result takes the divisor's sign).
static double py_mod1(double x) {
    double m = fmod(x, 1.0);
    if (m != 0.0) {
        if (m < 0.0) {
            m += 1.0;
        }
    } else {
        m = copysign(0.0, 1.0);
    }
    return m;
}

void gxk_target_state(double t, const double amp[3], const double period[3], const double phase[3], double *out) {
    double th[3] = {0.0, 0.0, 0.0};
    double d[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < 3; i++) {
        if (amp[i] == 0.0 || !isfinite(period[i])) {
            continue;
        }
        const double f = py_mod1(t / period[i] + phase[i] + 0.25);
        double val, slope;
        if (f < 0.5) {
            val = 4.0 * f - 1.0;
            slope = 4.0;
        } else {
            val = 3.0 - 4.0 * f;
            slope = -4.0;
        }
        th[i] = amp[i] * val;
        d[i] = amp[i] * slope / period[i];
    }
    double a[4], q[4];
    gxv_qmul(cos(0.5 * th[2]), 0.0, 0.0, sin(0.5 * th[2]), cos(0.5 * th[1]), 0.0, sin(0.5 * th[1]), 0.0, a);
    gxv_qmul(a[0], a[1], a[2], a[3], cos(0.5 * th[0]), sin(0.5 * th[0]), 0.0, 0.0, q);
    gxv_canonical4(q[0], q[1], q[2], q[3], out);
    const double sx = sin(th[0]), cx = cos(th[0]), sy = sin(th[1]), cy = cos(th[1]);
    out[4] = d[0] - d[2] * sy;
    out[5] = d[1] * cx + d[2] * cy * sx;
    out[6] = -d[1] * sx + d[2] * cy * cx;
}

/// er3bp._grad_g(x) @ v: -(I - 3 x xᵀ / |x|²) / |x|³, then the product.
static void grad_g_mv(double x0, double x1, double x2, double v0, double v1, double v2, double out[3]) {
    const double rr = gxv_dot(x0, x1, x2, x0, x1, x2);
    const double n = sqrt(rr);
    const double den = rr * n;
    const double x[3] = {x0, x1, x2};
    double g[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            const double eye = i == j ? 1.0 : 0.0;
            g[3 * i + j] = -(eye - 3.0 * (x[i] * x[j]) / rr) / den;
        }
    }
    gxv_mv(g, v0, v1, v2, out);
}

void gxk_snapshot(double t, const double *y, const double *p, const double q_tl[4], const double w_tl[3],
                  const double rpc[3], const double rpt[3], double *out) {
    const double du = p[GXK_SEG_DU], vu = p[GXK_SEG_VU], tu = p[GXK_SEG_TU], tu2 = p[GXK_SEG_TU2];
    const double mu = p[GXK_SEG_MU];
    const double mu1 = 1.0 - mu;
    double ms[6];
    moon_scalars(t / tu, p, ms);
    const double nu = ms[0], nd = ms[1], ndd = ms[2], nddd = ms[3], rem = ms[4], remd = ms[5];
    const double e0 = -rem;    // r_em_vec = [-r_em, 0, 0]
    const double ed0 = -remd;  // r_em_vec_dot
    const double r0 = y[0] / du, r1 = y[1] / du, r2 = y[2] / du;
    const double v0 = y[3] / vu, v1 = y[4] / vu, v2 = y[5] / vu;
    // gravity(r) = -mu inv(r) - (1 - mu) (inv(d) - inv(r_em_vec)), inv(x) = x / (|x|² |x|)
    const double d0 = r0 + e0, d1 = r1 + 0.0, d2 = r2 + 0.0;
    const double rr = gxv_dot(r0, r1, r2, r0, r1, r2);
    const double kr = rr * sqrt(rr);
    const double dd = gxv_dot(d0, d1, d2, d0, d1, d2);
    const double kd = dd * sqrt(dd);
    const double ee = gxv_dot(e0, 0.0, 0.0, e0, 0.0, 0.0);
    const double ke = ee * sqrt(ee);
    const double ie0 = e0 / ke, ie1 = 0.0 / ke, ie2 = 0.0 / ke;
    const double ga0 = -mu * (r0 / kr) - mu1 * (d0 / kd - ie0);
    const double ga1 = -mu * (r1 / kr) - mu1 * (d1 / kd - ie1);
    const double ga2 = -mu * (r2 / kr) - mu1 * (d2 / kd - ie2);
    // frame_accel: -2 ω×v - ω̇×r - ω×(ω×r), ω = [0, 0, ν̇], ω̇ = [0, 0, ν̈]
    double wv[3], wdr[3], wr[3], wwr[3];
    gxv_cross(0.0, 0.0, nd, v0, v1, v2, wv);
    gxv_cross(0.0, 0.0, ndd, r0, r1, r2, wdr);
    gxv_cross(0.0, 0.0, nd, r0, r1, r2, wr);
    gxv_cross(0.0, 0.0, nd, wr[0], wr[1], wr[2], wwr);
    const double a0 = ga0 + (-2.0 * wv[0] - wdr[0] - wwr[0]);
    const double a1 = ga1 + (-2.0 * wv[1] - wdr[1] - wwr[1]);
    const double a2 = ga2 + (-2.0 * wv[2] - wdr[2] - wwr[2]);
    // jerk_m
    double gr[3], gd[3], ge[3], wdv[3], wa[3], wddr[3], wdwr[3], wwdr[3], wwv[3], jk[3];
    grad_g_mv(r0, r1, r2, v0, v1, v2, gr);
    grad_g_mv(d0, d1, d2, v0 + ed0, v1 + 0.0, v2 + 0.0, gd);
    grad_g_mv(e0, 0.0, 0.0, ed0, 0.0, 0.0, ge);
    gxv_cross(0.0, 0.0, ndd, v0, v1, v2, wdv);
    gxv_cross(0.0, 0.0, nd, a0, a1, a2, wa);
    gxv_cross(0.0, 0.0, nddd, r0, r1, r2, wddr);
    gxv_cross(0.0, 0.0, ndd, wr[0], wr[1], wr[2], wdwr);
    gxv_cross(0.0, 0.0, nd, wdr[0], wdr[1], wdr[2], wwdr);
    gxv_cross(0.0, 0.0, nd, wv[0], wv[1], wv[2], wwv);
    for (int i = 0; i < 3; i++) {
        const double gdot = mu * gr[i] + mu1 * (gd[i] - ge[i]);
        jk[i] = (gdot - 2.0 * wdv[i] - 2.0 * wa[i] - wddr[i] - wdv[i] - wdwr[i] - wwdr[i] - wwv[i]);
    }
    // kinematics_from
    double hv[3], ra[3];
    gxv_cross(r0, r1, r2, v0, v1, v2, hv);
    const double hn = sqrt(gxv_dot(hv[0], hv[1], hv[2], hv[0], hv[1], hv[2]));
    const double rn = sqrt(gxv_dot(r0, r1, r2, r0, r1, r2));
    const double zh0 = hv[0] / hn, zh1 = hv[1] / hn, zh2 = hv[2] / hn;
    const double rdot = gxv_dot(r0, r1, r2, v0, v1, v2) / rn;
    gxv_cross(r0, r1, r2, a0, a1, a2, ra);
    const double hdot = gxv_dot(hv[0], hv[1], hv[2], ra[0], ra[1], ra[2]) / hn;
    const double za = gxv_dot(zh0, zh1, zh2, a0, a1, a2);
    const double zj = gxv_dot(zh0, zh1, zh2, jk[0], jk[1], jk[2]);
    const double wlm0 = 0.0, wlm1 = -hn / pow(rn, 2.0), wlm2 = -rn / hn * za;
    const double wdlm0 = 0.0;
    const double wdlm1 = -hdot / pow(rn, 2.0) + 2.0 * hn * rdot / pow(rn, 3.0);
    const double wdlm2 = -rn / hn * ((rdot / rn - 2.0 * hdot / hn) * za + zj);
    double c[9];
    dcm_lm(r0, r1, r2, hv, c);
    double wmi[3], tmp[3], tmp2[3], cx[3];
    gxv_mv(c, 0.0, 0.0, nd, wmi);
    const double wli0 = wlm0 + wmi[0], wli1 = wlm1 + wmi[1], wli2 = wlm2 + wmi[2];
    gxv_mv(c, 0.0, 0.0, ndd, tmp);
    gxv_cross(wlm0, wlm1, wlm2, wmi[0], wmi[1], wmi[2], cx);
    out[GXK_SN_W_LI_DOT] = (wdlm0 + tmp[0] - cx[0]) / tu2;
    out[GXK_SN_W_LI_DOT + 1] = (wdlm1 + tmp[1] - cx[1]) / tu2;
    out[GXK_SN_W_LI_DOT + 2] = (wdlm2 + tmp[2] - cx[2]) / tu2;
    gxv_mv(c, r0, r1, r2, out + GXK_SN_R_L);
    gxv_mv(c, e0, 0.0, 0.0, out + GXK_SN_R_EM_L);
    for (int i = 0; i < 3; i++) {
        out[GXK_SN_R_L + i] = out[GXK_SN_R_L + i] * du;
        out[GXK_SN_R_EM_L + i] = out[GXK_SN_R_EM_L + i] * du;
    }
    // the snapshot proper
    const double wl0 = wlm0 / tu, wl1 = wlm1 / tu, wl2 = wlm2 / tu;
    gxv_mv(c, y[6], y[7], y[8], out + GXK_SN_RHO);
    const double rho0 = out[GXK_SN_RHO], rho1 = out[GXK_SN_RHO + 1], rho2 = out[GXK_SN_RHO + 2];
    double cr[3];
    gxv_mv(c, y[9], y[10], y[11], tmp);
    gxv_cross(wl0, wl1, wl2, rho0, rho1, rho2, cr);
    for (int i = 0; i < 3; i++) {
        out[GXK_SN_RHO_DOT + i] = tmp[i] - cr[i];
    }
    gxv_canonical4(y[12], y[13], y[14], y[15], out + GXK_SN_Q_CL);
    double rcl[9], rtl[9];
    gxv_dcm(out + GXK_SN_Q_CL, rcl);
    const double w_li0 = wli0 / tu, w_li1 = wli1 / tu, w_li2 = wli2 / tu;
    out[GXK_SN_W_LI] = w_li0;
    out[GXK_SN_W_LI + 1] = w_li1;
    out[GXK_SN_W_LI + 2] = w_li2;
    gxv_mv(rcl, w_li0, w_li1, w_li2, tmp);
    for (int i = 0; i < 3; i++) {
        out[GXK_SN_W_CI + i] = y[16 + i];
        out[GXK_SN_W_CL + i] = y[16 + i] - tmp[i];
    }
    gxv_dcm(q_tl, rtl);
    gxv_mtv(rcl, rpc[0], rpc[1], rpc[2], tmp);
    gxv_mtv(rtl, rpt[0], rpt[1], rpt[2], tmp2);
    for (int i = 0; i < 3; i++) {
        out[GXK_SN_RHO_PP + i] = out[GXK_SN_RHO + i] + tmp[i] - tmp2[i];
    }
    double xc[3], xt[3];
    gxv_cross(out[GXK_SN_W_CL], out[GXK_SN_W_CL + 1], out[GXK_SN_W_CL + 2], rpc[0], rpc[1], rpc[2], xc);
    gxv_cross(w_tl[0], w_tl[1], w_tl[2], rpt[0], rpt[1], rpt[2], xt);
    gxv_mtv(rcl, xc[0], xc[1], xc[2], tmp);
    gxv_mtv(rtl, xt[0], xt[1], xt[2], tmp2);
    for (int i = 0; i < 3; i++) {
        out[GXK_SN_RHO_PP_DOT + i] = out[GXK_SN_RHO_DOT + i] + tmp[i] - tmp2[i];
    }
    out[GXK_SN_RANGE] = sqrt(gxv_dot(rho0, rho1, rho2, rho0, rho1, rho2));
    // q_c/t = canonical(conj(q_t/l) ⊗ q_c/l)
    double qct[4];
    const double *b = out + GXK_SN_Q_CL;
    gxv_qmul(q_tl[0], -q_tl[1], -q_tl[2], -q_tl[3], b[0], b[1], b[2], b[3], qct);
    gxv_canonical4(qct[0], qct[1], qct[2], qct[3], out + GXK_SN_Q_CT);
    for (int i = 0; i < 3; i++) {
        out[GXK_SN_TR + i] = y[i];
        out[GXK_SN_TV + i] = y[3 + i];
        out[GXK_SN_CR + i] = y[i] + y[6 + i];
        out[GXK_SN_CV + i] = y[3 + i] + y[9 + i];
    }
    out[GXK_SN_NU] = nu;
    for (int i = 0; i < 9; i++) {
        out[GXK_SN_C_LM + i] = c[i];
    }
}
