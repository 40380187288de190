// Unit tests: 6-DOF SDRE regulator (gnc/sdre.h): SDC structure, cone weight, gain hold/fault,
// golden-cycle replay (bit-identical run to run, digest for cross-target comparison) and zero
// heap use after reset over 1e5 cycles.
//
// Heap counting on glibc hosts (x86-64, and aarch64/riscv64 under qemu-user): this file
// replaces malloc/calloc/realloc/free for the whole runner with thin counters that forward to
// glibc's own allocator (__libc_malloc and friends), so any C-heap call made by the core or by
// SuiteSparse inside the measured window is seen. Elsewhere (bare metal) only the arena count is
// checked.
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "check_digest.h"
#include "data/sdre_golden_inputs.h"
#include "data/sdre_golden_expected.h"
#include "data/sdre_golden_replay.h"
#include "gnc/arena.h"
#include "gnc/mat.h"
#include "gnc/sdre.h"

void suite_sdre(void);
arena_t *test_shared_arena(void);  // test_arena.c

#if defined(__GLIBC__)
#define HEAP_COUNTING 1
extern void *__libc_malloc(size_t size);
extern void *__libc_calloc(size_t count, size_t size);
extern void *__libc_realloc(void *ptr, size_t size);
extern void __libc_free(void *ptr);
static volatile unsigned long heap_calls = 0UL;
void *malloc(size_t size)
{
    heap_calls++;
    return __libc_malloc(size);
}
void *calloc(size_t count, size_t size)
{
    heap_calls++;
    return __libc_calloc(count, size);
}
void *realloc(void *ptr, size_t size)
{
    heap_calls++;
    return __libc_realloc(ptr, size);
}
void free(void *ptr)
{
    if (ptr != NULL) {
        heap_calls++;
    }
    __libc_free(ptr);
}
#else
#define HEAP_COUNTING 0
#endif

static gnc_sdre_state_t st_a;  // large: static storage
static gnc_sdre_state_t st_b;
static double out_a[SDRE_GOLDEN_CYCLES * SDRE_GOLDEN_OUT];
static double out_b[SDRE_GOLDEN_CYCLES * SDRE_GOLDEN_OUT];

static void test_elerm_two_body_limit_is_hcw(void)
{
    // No Earth, omega_li = [0, -n, 0], r on -z: A_rr = diag(0, -n^2, 3 n^2), A_rv = [0 0 2n; 0 0 0; -2n 0 0].
    gnc_sdre_config_t cfg = gnc_sdre_config_default();
    cfg.gm_earth_m3s2 = 0.0;
    gnc_sdre_inputs_t in;
    gnc_sdre_example_inputs(&in);
    const double r = 7.0e6;
    const double n = sqrt(cfg.gm_moon_m3s2 / (r * r * r));
    memset(in.omega_li_radps, 0, sizeof(in.omega_li_radps));
    memset(in.omega_li_dot_radps2, 0, sizeof(in.omega_li_dot_radps2));
    in.omega_li_radps[1] = -n;
    in.r_target_moon_m[0] = 0.0;
    in.r_target_moon_m[1] = 0.0;
    in.r_target_moon_m[2] = -r;
    static gnc_sdre_problem_t p;
    CHECK(gnc_sdre_build_problem(&cfg, cos(cfg.cone_half_angle_rad), &in, &p));
    const double want_rr[9] = {0, 0, 0, 0, -n * n, 0, 0, 0, 3 * n * n};
    const double want_rv[9] = {0, 0, 2 * n, 0, 0, 0, -2 * n, 0, 0};
    for (unsigned i = 0U; i < 3U; i++) {
        CHECK_NEAR(p.a[i * GNC_SDRE_NX + 3U + i], 1.0, 0.0);
        for (unsigned j = 0U; j < 3U; j++) {
            CHECK_NEAR(p.a[(3U + i) * GNC_SDRE_NX + j], want_rr[i * 3U + j], 1e-12 * n * n);
            CHECK_NEAR(p.a[(3U + i) * GNC_SDRE_NX + 3U + j], want_rv[i * 3U + j], 1e-15);
        }
        CHECK_NEAR(p.b[(3U + i) * GNC_SDRE_NU + i], 1.0, 0.0);
        CHECK_NEAR(p.b[(9U + i) * GNC_SDRE_NU + 3U + i], 1.0 / cfg.inertia_kgm2[i], 0.0);
    }
    // Attitude: xi_dot = 1/2 (eta I + [xi]x) omega; omega_dot = -J^-1 [omega]x J omega.
    const double eta = in.q_err[0];
    CHECK_NEAR(p.a[6U * GNC_SDRE_NX + 9U], 0.5 * eta, 1e-15);
    CHECK_NEAR(p.a[6U * GNC_SDRE_NX + 10U], -0.5 * in.q_err[3], 1e-15);
    double w_dot[3];
    const double *w = in.omega_radps;
    const double *jj = cfg.inertia_kgm2;
    const double jw[3] = {jj[0] * w[0], jj[1] * w[1], jj[2] * w[2]};
    const double wxjw[3] = {w[1] * jw[2] - w[2] * jw[1], w[2] * jw[0] - w[0] * jw[2], w[0] * jw[1] - w[1] * jw[0]};
    for (unsigned i = 0U; i < 3U; i++) {
        w_dot[i] = 0.0;
        for (unsigned j = 0U; j < 3U; j++) {
            w_dot[i] += p.a[(9U + i) * GNC_SDRE_NX + 9U + j] * w[j];
        }
        CHECK_NEAR(w_dot[i], -wxjw[i] / jj[i], 1e-18);
    }
}

static void test_cone_weight(void)
{
    gnc_sdre_config_t cfg = gnc_sdre_config_default();
    cfg.range_scale_m = 0.0;  // constant weights here; the range schedule has its own test
    gnc_sdre_inputs_t in;
    gnc_sdre_example_inputs(&in);
    const double id[4] = {1, 0, 0, 0};
    memcpy(in.q_tl, id, sizeof(id));
    static gnc_sdre_problem_t p;
    const double cb = cos(cfg.cone_half_angle_rad);
    // On the axis: inside (l < 0), zero distance from the axis, W_z = 0, Q_bar = Q.
    const double on_axis[3] = {-30, 0, 0};
    memcpy(in.rho_m, on_axis, sizeof(on_axis));
    CHECK(gnc_sdre_build_problem(&cfg, cb, &in, &p));
    CHECK_NEAR(p.cone_l_m, -30.0 + 30.0 * cb, 1e-12);
    CHECK_NEAR(p.cone_wz, 0.0, 0.0);
    CHECK_NEAR(p.q[3U * GNC_SDRE_NX + 3U], cfg.q_diag[3], 0.0);
    // 45 deg off the axis at 10 m lateral: outside, W_z = w0 (10/d_ref)^2, Q_bar - Q = W_z g g'.
    const double off[3] = {-10, 0, -10};
    memcpy(in.rho_m, off, sizeof(off));
    CHECK(gnc_sdre_build_problem(&cfg, cb, &in, &p));
    CHECK(p.cone_l_m > 0.0);
    CHECK_NEAR(p.cone_wz, cfg.cone_w0 * (10.0 / cfg.cone_d_ref_m) * (10.0 / cfg.cone_d_ref_m), 1e-12);
    const double rn = sqrt(200.0);
    const double g[3] = {1.0 + cb * (-10.0 / rn), 0.0, cb * (-10.0 / rn)};  // -p + cos(b) rho/|rho|
    for (unsigned i = 0U; i < 3U; i++) {
        for (unsigned j = 0U; j < 3U; j++) {
            const double dq = p.q[(3U + i) * GNC_SDRE_NX + 3U + j] - ((i == j) ? cfg.q_diag[3U + i] : 0.0);
            CHECK_NEAR(dq, p.cone_wz * g[i] * g[j], 1e-12);
        }
    }
    // Bad inputs are refused.
    in.rho_m[1] = NAN;
    CHECK(!gnc_sdre_build_problem(&cfg, cb, &in, &p));
}

static void test_gain_drives_towards_target_and_holds_on_failure(void)
{
    (void)test_shared_arena();
    const gnc_sdre_config_t cfg = gnc_sdre_config_default();
    gnc_sdre_inputs_t in;
    gnc_sdre_example_inputs(&in);
    CHECK(gnc_sdre_reset(&cfg, &st_a, &in) == GNC_SDRE_RESET_OK);
    gnc_sdre_output_t o;
    const double far[3] = {-30, 0, 0};
    memcpy(in.rho_m, far, sizeof(far));
    memset(in.rho_dot_mps, 0, sizeof(in.rho_dot_mps));
    gnc_sdre_update(&cfg, &st_a, &in, &o);
    CHECK(o.solver_status == GNC_RICCATI_CONVERGED);
    CHECK(!o.fault && !o.gain_held);
    CHECK(o.u[0] > 0.0);  // accelerate along +x, towards the target
    CHECK(o.residual < 1e-10);
    // An input the solver rejects (R so small that G overflows): the last good gain is held for
    // hold_cycles_max cycles, then the fault flag is raised and u = 0.
    gnc_sdre_config_t bad = cfg;
    bad.r_diag[0] = 1e-300;
    for (uint32_t k = 1U; k <= cfg.hold_cycles_max + 2U; k++) {
        gnc_sdre_update(&bad, &st_a, &in, &o);
        CHECK(o.solver_status != GNC_RICCATI_CONVERGED);
        if (k <= cfg.hold_cycles_max) {
            CHECK(o.gain_held && !o.fault);
            CHECK(o.u[0] > 0.0);
        } else {
            CHECK(o.fault && !o.gain_held);
            CHECK_NEAR(o.u[0], 0.0, 0.0);
        }
        CHECK(gnc_mat_all_finite(o.u, GNC_SDRE_NU));
    }
    gnc_sdre_update(&cfg, &st_a, &in, &o);
    CHECK(o.solver_status == GNC_RICCATI_CONVERGED && !o.fault);
    const gnc_sdre_counters_t c = gnc_sdre_counters(&st_a);
    CHECK(c.held_cycles == cfg.hold_cycles_max);
    CHECK(c.fault_cycles == 2U);
    // NaN navigation input: fault at once (no state to apply a gain to), never NaN out.
    in.q_err[2] = NAN;
    gnc_sdre_update(&cfg, &st_a, &in, &o);
    CHECK(o.fault && (o.solver_status == GNC_RICCATI_INVALID_INPUT));
    CHECK(gnc_mat_all_finite(o.u, GNC_SDRE_NU));
    // Reset refuses a bad configuration.
    bad = cfg;
    bad.inertia_kgm2[1] = -1.0;
    CHECK(gnc_sdre_reset(&bad, &st_a, NULL) == GNC_SDRE_RESET_BAD_CONFIG);
}

// The range schedule scales the position weights by s^2 = (1 + r/r_s)^-2, and with it the gain
// ratio K_rho / K_v that sets the LQR's cruise speed ~ (K_rho / K_v) r: constant weights give a
// speed growing with range (~100 m/s at 10 km), the schedule keeps it ~ 0.01 r_s far out.
static void test_range_schedule_bounds_the_cruise_speed(void)
{
    gnc_sdre_config_t cfg = gnc_sdre_config_default();
    gnc_sdre_inputs_t in;
    gnc_sdre_example_inputs(&in);
    static gnc_sdre_problem_t p;
    const double cb = cos(cfg.cone_half_angle_rad);
    const double far[3] = {-10000.0, 0.0, 0.0};
    memcpy(in.rho_m, far, sizeof(far));
    CHECK(gnc_sdre_build_problem(&cfg, cb, &in, &p));
    const double s = 1.0 / (1.0 + (10000.0 / cfg.range_scale_m));
    CHECK_NEAR(p.q[0], cfg.q_diag[0] * s * s, 1e-18);
    CHECK(p.q[3U * GNC_SDRE_NX + 3U] >= cfg.q_diag[3]);  // velocity weights not scaled (plus the cone term)
    static gnc_riccati_solver_t solver;
    static double x[GNC_SDRE_NX * GNC_SDRE_NX];
    static double k[GNC_SDRE_NU * GNC_SDRE_NX];
    gnc_riccati_config_t rc = gnc_riccati_config_default(GNC_SDRE_NX, GNC_SDRE_NU);
    rc.backend = GNC_RICCATI_BACKEND_DENSE;  // the gain is the same on KLU (test_riccati); no arena needed
    double speed[2];
    for (int pass = 0; pass < 2; pass++) {
        cfg.range_scale_m = (pass == 0) ? 100.0 : 0.0;
        CHECK(gnc_sdre_build_problem(&cfg, cb, &in, &p));
        CHECK(gnc_riccati_init(&solver, &rc, NULL, NULL) == GNC_RICCATI_INIT_OK);
        gnc_riccati_result_t res;
        CHECK(gnc_riccati_solve(&solver, p.a, p.b, p.q, p.r, NULL, x, k, &res) == GNC_RICCATI_CONVERGED);
        gnc_riccati_release(&solver);
        speed[pass] = 10000.0 * fabs(k[0] / k[3]);  // x-axis: K_rho,x / K_v,x times the range
        printf("  sdre range schedule: cruise speed at 10 km %.3f m/s (scale %.0f m)\n", speed[pass], cfg.range_scale_m);
    }
    CHECK(speed[0] < 2.0);    // scheduled: about 1 m/s
    CHECK(speed[0] > 0.5);
    CHECK(speed[1] > 50.0);   // constant weights: tens of m/s
}

static void test_golden_replay_bit_identical(void)
{
    (void)test_shared_arena();
    CHECK(sdre_golden_replay(&st_a, out_a));
    CHECK(sdre_golden_replay(&st_b, out_b));
    CHECK(memcmp(out_a, out_b, sizeof(out_a)) == 0);
    CHECK_DIGEST("sdre.golden", out_a, SDRE_GOLDEN_CYCLES * SDRE_GOLDEN_OUT);
    // Agreement with the host reference: 1e-9 of each channel's largest magnitude (a target's
    // libm or rounding may shift the last Newton step; the residual tolerance is 1e-12).
    double scale[GNC_SDRE_NU] = {0};
    for (unsigned k = 0U; k < SDRE_GOLDEN_CYCLES; k++) {
        for (unsigned i = 0U; i < GNC_SDRE_NU; i++) {
            const double v = fabs(sdre_golden_expected[k * SDRE_GOLDEN_OUT + i]);
            scale[i] = (v > scale[i]) ? v : scale[i];
        }
    }
    double worst = 0.0;
    bool all_converged = true;
    for (unsigned k = 0U; k < SDRE_GOLDEN_CYCLES; k++) {
        for (unsigned i = 0U; i < GNC_SDRE_NU; i++) {
            const double d = fabs(out_a[k * SDRE_GOLDEN_OUT + i] - sdre_golden_expected[k * SDRE_GOLDEN_OUT + i]);
            worst = (d / scale[i] > worst) ? d / scale[i] : worst;
        }
        all_converged = all_converged && (out_a[k * SDRE_GOLDEN_OUT + 7U] == (double)GNC_RICCATI_CONVERGED);
    }
    CHECK(all_converged);
    CHECK(worst <= 1e-9);
}

static void test_no_heap_after_reset_1e5_cycles(void)
{
    arena_t *arena = test_shared_arena();
    const gnc_sdre_config_t cfg = gnc_sdre_config_default();
    gnc_sdre_inputs_t in;
    sdre_golden_row(0U, &in);
    CHECK(gnc_sdre_reset(&cfg, &st_a, &in) == GNC_SDRE_RESET_OK);
    const gnc_arena_stats_t before = gnc_arena_stats(arena);
    const uint32_t full_before = gnc_riccati_counters(&st_a.solver).full_factors;
#if HEAP_COUNTING
    // The counter itself works: one malloc and one free are two calls.
    const unsigned long probe = heap_calls;
    void *volatile p = malloc(32U);
    free(p);
    CHECK(heap_calls == probe + 2UL);
    const unsigned long heap_before = heap_calls;
#endif
    // 1e5 cycles, ping-pong over the recorded approach so consecutive inputs stay close.
    uint32_t not_converged = 0U;
    uint64_t iterations = 0U;
    for (uint32_t c = 0U; c < 100000U; c++) {
        const uint32_t period = 2U * (SDRE_GOLDEN_CYCLES - 1U);
        const uint32_t ph = c % period;
        const unsigned k = (ph < SDRE_GOLDEN_CYCLES) ? ph : (period - ph);
        gnc_sdre_output_t o;
        sdre_golden_row(k, &in);
        gnc_sdre_update(&cfg, &st_a, &in, &o);
        not_converged += (o.solver_status == GNC_RICCATI_CONVERGED) ? 0U : 1U;
        iterations += o.iterations;
    }
#if HEAP_COUNTING
    CHECK(heap_calls == heap_before);
#endif
    const gnc_arena_stats_t after = gnc_arena_stats(arena);
    CHECK(after.requests == before.requests);
    CHECK(after.frees == before.frees);
    CHECK(after.in_use_bytes == before.in_use_bytes);
    CHECK(not_converged == 0U);
    CHECK(gnc_riccati_counters(&st_a.solver).full_factors == full_before);
    CHECK(iterations < 100000U * 8U);
}

void suite_sdre(void)
{
    RUN_TEST(test_elerm_two_body_limit_is_hcw);
    RUN_TEST(test_cone_weight);
    RUN_TEST(test_range_schedule_bounds_the_cruise_speed);
    RUN_TEST(test_gain_drives_towards_target_and_holds_on_failure);
    RUN_TEST(test_golden_replay_bit_identical);
    RUN_TEST(test_no_heap_after_reset_1e5_cycles);
}
