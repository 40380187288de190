/// @file gx_derived.c
/// What the ground derives from the truth every cycle (gx_kernels.h): the sensors' measurement
/// geometry, the telemetry row's attitude terms, the contact screen and the Δv account's split. Each is
/// its Python reference spelled operation for operation; keep them so.
#include "gx_kernels.h"

#include <math.h>

#include "gx_vec.h"

/// quaternion.from_rotvec into out[0:4].
static void from_rotvec(double p0, double p1, double p2, double out[4]) {
    const double th = sqrt(gxv_dot(p0, p1, p2, p0, p1, p2));
    if (th < 1e-12) {
        gxv_canonical4(1.0, 0.5 * p0, 0.5 * p1, 0.5 * p2, out);
        return;
    }
    const double s = sin(0.5 * th) / th;
    out[0] = cos(0.5 * th);
    out[1] = s * p0;
    out[2] = s * p1;
    out[3] = s * p2;
}

/// thrusters.tilt: the unit vector d rotated by the small angles a1, a2 about its two normal axes
/// (normal_basis: e1 = d × helper normalised, e2 = d × e1), th = hypot(a1, a2) (Python's), into l.
static void tilt(double d0, double d1, double d2, double a1, double a2, double th, double l[3]) {
    double e1[3], e2[3];
    if (fabs(d0) < 0.9) {
        gxv_cross(d0, d1, d2, 1.0, 0.0, 0.0, e1);
    } else {
        gxv_cross(d0, d1, d2, 0.0, 1.0, 0.0, e1);
    }
    const double n1 = sqrt(gxv_dot(e1[0], e1[1], e1[2], e1[0], e1[1], e1[2]));
    const double e10 = e1[0] / n1, e11 = e1[1] / n1, e12 = e1[2] / n1;
    gxv_cross(d0, d1, d2, e10, e11, e12, e2);
    if (th == 0.0) {
        l[0] = d0;
        l[1] = d1;
        l[2] = d2;
        return;
    }
    // Rodrigues about k = (a1 e1 + a2 e2) / th; k ⟂ d, so the k (k · d) term vanishes
    const double k0 = (a1 * e10 + a2 * e2[0]) / th;
    const double k1 = (a1 * e11 + a2 * e2[1]) / th;
    const double k2 = (a1 * e12 + a2 * e2[2]) / th;
    double c[3];
    gxv_cross(k0, k1, k2, d0, d1, d2, c);
    const double ct = cos(th), st = sin(th);
    l[0] = d0 * ct + c[0] * st;
    l[1] = d1 * ct + c[1] * st;
    l[2] = d2 * ct + c[2] * st;
}

void gxk_pulse_axis(const double d[3], double a1, double a2, double th, const double pos[3], double out[6]) {
    tilt(d[0], d[1], d[2], a1, a2, th, out);
    gxv_cross(pos[0], pos[1], pos[2], out[0], out[1], out[2], out + 3);
}

/// quaternion.angle of a canonical quaternion q: 2 atan2(|q_v|, q_0).
static double angle_of(const double q[4]) {
    return 2.0 * atan2(sqrt(gxv_dot(q[1], q[2], q[3], q[1], q[2], q[3])), q[0]);
}

void gxk_measurement(const double *in, double r, int valid, double r_meas, double a1, double a2, double th,
                     int wac, double u, double *out) {
    const double *rho = in, *rho_dot = in + 3, *q_cl = in + 6, *w_ci = in + 10, *q_ct = in + 13;
    const double *n_vel = in + 17, *n_att = in + 20, *n_rate = in + 23, *axis = in + 26;
    if (valid) {
        double l[3];
        tilt(rho[0] / r, rho[1] / r, rho[2] / r, a1, a2, th, l);
        const double m = gxv_max(r_meas, 0.0);
        out[0] = m * l[0];
        out[1] = m * l[1];
        out[2] = m * l[2];
    } else {
        out[0] = 0.0;
        out[1] = 0.0;
        out[2] = 0.0;
    }
    const double x0 = out[0] - rho[0], x1 = out[1] - rho[1], x2 = out[2] - rho[2];
    const double pos_err = sqrt(gxv_dot(x0, x1, x2, x0, x1, x2));
    for (int i = 0; i < 3; i++) {
        out[3 + i] = rho_dot[i] + pos_err * n_vel[i];
    }
    double dq[4], q[4], dqc[4];
    from_rotvec(n_att[0], n_att[1], n_att[2], dq);
    gxv_qmul(q_cl[0], q_cl[1], q_cl[2], q_cl[3], dq[0], dq[1], dq[2], dq[3], q);
    gxv_canonical4(q[0], q[1], q[2], q[3], out + 6);
    gxv_canonical4(dq[0], dq[1], dq[2], dq[3], dqc);  // quaternion.angle(dq)
    const double att_err = angle_of(dqc);
    for (int i = 0; i < 3; i++) {
        out[10 + i] = w_ci[i] + att_err * n_rate[i];
    }
    if (wac) {
        const double na = sqrt(gxv_dot(axis[0], axis[1], axis[2], axis[0], axis[1], axis[2]));
        const double b0 = axis[0] / na, b1 = axis[1] / na, b2 = axis[2] / na;
        double e[4];
        from_rotvec(b0 * u, b1 * u, b2 * u, e);
        gxv_qmul(q_ct[0], q_ct[1], q_ct[2], q_ct[3], e[0], e[1], e[2], e[3], q);
        gxv_canonical4(q[0], q[1], q[2], q[3], out + 13);
    } else {
        out[13] = 1.0;
        out[14] = 0.0;
        out[15] = 0.0;
        out[16] = 0.0;
    }
    out[17] = sqrt(gxv_dot(out[0], out[1], out[2], out[0], out[1], out[2]));
}

void gxk_row_geometry(const double *in, double *out) {
    const double *q_cl = in, *rho = in + 4, *q_ct = in + 7;
    gxv_canonical4(q_cl[0], q_cl[1], q_cl[2], q_cl[3], out);
    const double q1 = q_cl[0], q2 = q_cl[1], q3 = q_cl[2], q4 = q_cl[3];
    // body x in LVLH: the first row of dcm(q_c/l) (the raw quaternion, as world.pointing_error_deg)
    const double x0 = 1.0 - 2.0 * (q3 * q3 + q4 * q4);
    const double x1 = 2.0 * (q2 * q3 + q1 * q4);
    const double x2 = 2.0 * (q2 * q4 - q1 * q3);
    const double m = gxv_max(sqrt(gxv_dot(rho[0], rho[1], rho[2], rho[0], rho[1], rho[2])), 1e-12);
    const double l0 = -rho[0] / m, l1 = -rho[1] / m, l2 = -rho[2] / m;
    double c[3];
    gxv_cross(x0, x1, x2, l0, l1, l2, c);
    out[4] = atan2(sqrt(gxv_dot(c[0], c[1], c[2], c[0], c[1], c[2])), gxv_dot(x0, x1, x2, l0, l1, l2));
    gxv_canonical4(q_ct[0], q_ct[1], q_ct[2], q_ct[3], out + 6);
    out[5] = angle_of(out + 6);
}

int32_t gxk_first_possible_touch(double ax, double ay, double az, double aw, double a1, double a2, double a3,
                                 double bx, double by, double bz, double bw, double b1, double b2, double b3,
                                 int32_t n, double half_length, double radius, double target_radius,
                                 double margin) {
    if (aw * bw + a1 * b1 + a2 * b2 + a3 * b3 < 0.0) {  // the shorter way round
        bw = -bw;
        b1 = -b1;
        b2 = -b2;
        b3 = -b3;
    }
    for (int32_t i = 1; i <= n; i++) {
        const double u = (double)i / (double)n;
        const double w = 1.0 - u;
        const double x = w * ax + u * bx, y = w * ay + u * by, z = w * az + u * bz;
        double q1 = w * aw + u * bw, q2 = w * a1 + u * b1, q3 = w * a2 + u * b2, q4 = w * a3 + u * b3;
        const double qn = sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4);
        q1 = q1 / qn;
        q2 = q2 / qn;
        q3 = q3 / qn;
        q4 = q4 / qn;
        // the target centre in chaser body axes: dcm(q) (-ρ), rows as quaternion.dcm
        const double p0 = -((1.0 - 2.0 * (q3 * q3 + q4 * q4)) * x + 2.0 * (q2 * q3 + q1 * q4) * y
                            + 2.0 * (q2 * q4 - q1 * q3) * z);
        const double p1 = -(2.0 * (q2 * q3 - q1 * q4) * x + (1.0 - 2.0 * (q2 * q2 + q4 * q4)) * y
                            + 2.0 * (q3 * q4 + q1 * q2) * z);
        const double p2 = -(2.0 * (q2 * q4 + q1 * q3) * x + 2.0 * (q3 * q4 - q1 * q2) * y
                            + (1.0 - 2.0 * (q2 * q2 + q3 * q3)) * z);
        const double d_axial = gxv_max(0.0, fabs(p0) - half_length);
        const double d_radial = gxv_max(0.0, hypot(p1, p2) - radius);
        if (hypot(d_axial, d_radial) - target_radius <= margin) {
            return i;
        }
    }
    return 0;
}

int32_t gxk_dv_split(const double *in, int32_t n, const double *pos, const double *neg, double force_n,
                     double mass, double *last_frac, double *att_frac, double split[2]) {
    const double *force = in, *torque = in + 3, *on = in + 6;
    double trans = 0.0;
    double att = 0.0;
    int32_t fired_n = 0;
    for (int32_t j = 0; j < n; j++) {
        double df = 0.0, dfn = 0.0, dn = 0.0, dnn = 0.0;
        for (int32_t i = 0; i < 3; i++) {
            df += gxv_max(force[i], 0.0) * pos[i * n + j];
        }
        for (int32_t i = 0; i < 3; i++) {
            dfn += gxv_max(-force[i], 0.0) * neg[i * n + j];
        }
        for (int32_t i = 0; i < 3; i++) {
            dn += gxv_max(torque[i], 0.0) * pos[(3 + i) * n + j];
        }
        for (int32_t i = 0; i < 3; i++) {
            dnn += gxv_max(-torque[i], 0.0) * neg[(3 + i) * n + j];
        }
        const double d_force = df + dfn;
        const double d_torque = dn + dnn;
        const double demand = d_force + d_torque;
        const double frac = demand > 0.0 ? d_torque / demand : last_frac[j];
        const int fired = on[j] > 0.0;
        if (demand > 0.0 && fired) {
            last_frac[j] = frac;
        }
        att_frac[j] = frac;
        const double dv = on[j] * force_n / mass;
        trans += dv * (1.0 - frac);
        att += dv * frac;
        fired_n += fired;
    }
    split[0] = trans;
    split[1] = att;
    return fired_n;
}
