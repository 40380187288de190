// gnc_bench: cost of one GNC cycle (gnc_mission_update) per mode, on recorded cycles.
//
// Usage: gnc_bench [--json] [--cycles N] [--no-callgrind]
//
// 1. Record: for each mode (HOLD, TRANSFER, GLIDESLOPE, FINAL, SAFE) a closed loop from a fresh
//    reset is run against a simple world (the ELERM with a constant NRHO-aposelene ephemeris, ideal
//    thrusters, noisy WAC-class measurements from a fixed seed) until the mode is entered, then N
//    cycles more; every cycle's inputs are stored.
// 2. Replay: each recording is replayed from a fresh reset (the same outputs, bit for bit, are
//    checked), and the window cycles are timed with CLOCK_THREAD_CPUTIME_ID (the cycle's CPU time;
//    wall-clock time on a shared machine adds preemption). malloc/calloc/realloc/free are
//    interposed here (glibc's __libc_* underneath) and counted from the end of the reset, so
//    heap_allocs_after_init is the number of C-heap calls made by the replayed cycles; the
//    SuiteSparse arena's request count is reported too.
// 3. Instructions: unless --no-callgrind, the tool re-runs itself under
//    `valgrind --tool=callgrind` (child mode --callgrind-child DIR): there each window cycle is
//    bracketed by CALLGRIND_ZERO_STATS / CALLGRIND_DUMP_STATS_AT, and the parent reads the
//    "summary:" (Ir) line of every dump. Callgrind counts are exact and repeatable.
// Host-only tool: clocks, stdio, fork/exec and the heap (before reset) are allowed here.
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <valgrind/callgrind.h>

#include "gnc/arena.h"
#include "gnc/mission.h"
#include "gnc/quat.h"
#include "gnc/vec3.h"

// ---- heap interposition (counts only while `heap_counting` is set) ----
extern void *__libc_malloc(size_t size);
extern void *__libc_calloc(size_t n, size_t size);
extern void *__libc_realloc(void *p, size_t size);
extern void __libc_free(void *p);
void *malloc(size_t size);
void *calloc(size_t n, size_t size);
void *realloc(void *p, size_t size);
void free(void *p);

static volatile int heap_counting;
static unsigned long heap_calls;

void *malloc(size_t size)
{
    heap_calls += heap_counting ? 1UL : 0UL;
    return __libc_malloc(size);
}

void *calloc(size_t n, size_t size)
{
    heap_calls += heap_counting ? 1UL : 0UL;
    return __libc_calloc(n, size);
}

void *realloc(void *p, size_t size)
{
    heap_calls += heap_counting ? 1UL : 0UL;
    return __libc_realloc(p, size);
}

void free(void *p)
{
    heap_calls += (heap_counting && (p != NULL)) ? 1UL : 0UL;
    __libc_free(p);
}

// ---- scenarios ----
#define DT 0.5
#define MODES 5U
#define MAX_WINDOW 2000U
#define MAX_RECORD 16000U

typedef struct {
    const char *name;
    gnc_mode_t mode;
} bench_mode_t;

static const bench_mode_t bench_modes[MODES] = {{"HOLD", GNC_MODE_HOLD},
                                                {"TRANSFER", GNC_MODE_TRANSFER},
                                                {"GLIDESLOPE", GNC_MODE_GLIDESLOPE},
                                                {"FINAL", GNC_MODE_FINAL},
                                                {"SAFE", GNC_MODE_SAFE}};

typedef struct {
    gnc_mission_input_t in[MAX_RECORD];
    unsigned count;        ///< cycles recorded (warm-up + window)
    unsigned window_start; ///< first cycle in the mode
    double out_hash;       ///< sum of outputs, for the replay identity check
} recording_t;

static gnc_mission_config_t cfg;
static gnc_mission_state_t st;
static gnc_gls_plan_t short_plan;
static recording_t rec[MODES];
static unsigned char arena_buf[4U * 1024U * 1024U];
static arena_t arena;
static double cycle_us[MODES][MAX_WINDOW];

typedef struct {
    double t;
    double x[6];
    double q[4];
    double w[3];
    uint64_t rng;
    unsigned k;
} world_t;

static double uniform01(world_t *w)
{
    w->rng ^= w->rng << 13;
    w->rng ^= w->rng >> 7;
    w->rng ^= w->rng << 17;
    return ((double)(w->rng >> 11) + 0.5) / 9007199254740992.0;
}

static double normal(world_t *w)
{
    const double u1 = uniform01(w);
    const double u2 = uniform01(w);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

static gnc_ephem_t world_ephem(void)
{
    gnc_sdre_inputs_t ex;
    gnc_sdre_example_inputs(&ex);
    gnc_ephem_t e;
    gnc_v3_copy(ex.omega_li_radps, e.omega_li_radps);
    gnc_v3_copy(ex.omega_li_dot_radps2, e.omega_li_dot_radps2);
    gnc_v3_copy(ex.r_target_moon_m, e.r_target_moon_m);
    gnc_v3_copy(ex.r_earth_moon_m, e.r_earth_moon_m);
    return e;
}

static void world_measure(world_t *w, gnc_mission_input_t *in)
{
    memset(in, 0, sizeof(*in));
    in->t_s = w->t;
    const double r = gnc_v3_norm(w->x);
    // The suite of the start range (sensors switch only at hold points; the scenarios stay in one).
    in->rel.suite = (uint8_t)((r > 10000.0) ? GNC_SUITE_ISL : ((r > 1000.0) ? GNC_SUITE_NAC : GNC_SUITE_WAC));
    double sp;
    double sv;
    gnc_nav_sigma(&cfg.nav.suite[in->rel.suite], r, &sp, &sv);
    for (size_t i = 0U; i < 3U; i++) {
        in->rel.rho_m[i] = w->x[i] + sp * normal(w);
        in->rel.rho_dot_mps[i] = w->x[3U + i] + sv * normal(w);
    }
    in->rel.pos_valid = in->rel.pos_fresh = in->rel.vel_valid = in->rel.vel_fresh = true;
    gnc_q_copy(w->q, in->q_c_l);
    in->ephem = world_ephem();
    double wl[3];
    gnc_q_rotate(w->q, in->ephem.omega_li_radps, wl);
    gnc_v3_add(w->w, wl, in->w_c_i_radps);
    in->att_valid = in->att_fresh = in->rate_valid = in->rate_fresh = true;
    gnc_q_copy(w->q, in->q_c_t);
    in->tgt_att_valid = in->tgt_att_fresh = (r < 1000.0);
    in->ephem_fresh = (w->k % 20U) == 0U;
}

static void world_advance(world_t *w, const gnc_mission_output_t *out)
{
    double a[36];
    double phi[36];
    double gam[18];
    const gnc_ephem_t e = world_ephem();
    (void)gnc_nav_elerm_matrix(&cfg.nav, &e, a);
    gnc_nav_discretise(a, DT, phi, gam);
    double qc[4];
    double acc[3];
    gnc_q_conj(w->q, qc);
    gnc_q_rotate(qc, out->force_body_n, acc);
    gnc_v3_scale(acc, 1.0 / cfg.mass_kg, acc);
    double xn[6];
    for (size_t i = 0U; i < 6U; i++) {
        xn[i] = 0.0;
        for (size_t j = 0U; j < 6U; j++) {
            xn[i] += phi[i * 6U + j] * w->x[j];
        }
        for (size_t j = 0U; j < 3U; j++) {
            xn[i] += gam[i * 3U + j] * acc[j];
        }
    }
    memcpy(w->x, xn, sizeof(xn));
    const double *jj = cfg.sdre.inertia_kgm2;
    for (unsigned k = 0U; k < 10U; k++) {
        const double h = DT / 10.0;
        const double jw[3] = {jj[0] * w->w[0], jj[1] * w->w[1], jj[2] * w->w[2]};
        double c[3];
        double qd[4];
        gnc_v3_cross(w->w, jw, c);
        gnc_q_derivative(w->q, w->w, qd);
        for (size_t i = 0U; i < 3U; i++) {
            w->w[i] += h * (out->torque_body_nm[i] - c[i]) / jj[i];
        }
        for (size_t i = 0U; i < 4U; i++) {
            w->q[i] += h * qd[i];
        }
        (void)gnc_q_normalize(w->q, w->q);
    }
    w->t += DT;
    w->k++;
}

// The bench configuration: the default mission with the glideslope shortened to its last arc so
// that FINAL is reached in a few thousand cycles (the same trick as tests/c/test_mission.c).
static void configure(void)
{
    gnc_mission_config_default(&cfg);
    const gnc_gls_plan_t *p = &gnc_gls_hp3_hp4;
    const uint32_t first = p->node_count - 2U;
    short_plan = *p;
    short_plan.node_count = 2U;
    for (uint32_t k = 0U; k < 2U; k++) {
        short_plan.node[k] = p->node[first + k];
        short_plan.node[k].t_s -= p->node[first].t_s;
    }
    short_plan.arc[0] = p->arc[first];
    short_plan.leg_epoch_s = p->leg_epoch_s + p->node[first].t_s;
    short_plan.duration_s = p->duration_s - p->node[first].t_s;
    cfg.guid.plan = &short_plan;
    gnc_v3_copy(short_plan.node[0].rho_m, cfg.guid.hp_m[3]);
    cfg.guid.hp_depart_s[3] = short_plan.leg_epoch_s;
}

static int reset(void)
{
    if (gnc_mission_reset(&cfg, &st) != GNC_MISSION_RESET_OK) {
        fprintf(stderr, "gnc_bench: gnc_mission_reset failed\n");
        return -1;
    }
    return 0;
}

static double out_sum(const gnc_mission_output_t *o)
{
    double s = (double)o->mode + (double)o->hp_index + (double)o->sdre_iter;
    for (size_t i = 0U; i < 3U; i++) {
        s += o->force_body_n[i] * (double)(i + 1U) + o->torque_body_nm[i] * (double)(i + 7U);
    }
    return s;
}

// Start point and time of each scenario; the SAFE one is aborted by a ground command.
static void scenario_start(unsigned m, world_t *w)
{
    memset(w, 0, sizeof(*w));
    gnc_q_identity(w->q);
    w->rng = 0x2545F4914F6CDD1DULL + m;
    const gnc_xfer_leg_t *leg2 = &gnc_xfer_legs[2];
    switch (bench_modes[m].mode) {
    case GNC_MODE_HOLD:
        gnc_v3_set(w->x, -103.0, 2.0, -1.5);
        w->t = 1000.0;
        break;
    case GNC_MODE_TRANSFER:
        gnc_v3_copy(leg2->rho0_m, w->x);
        w->t = leg2->leg_epoch_s - 601.0;
        break;
    default:  // GLIDESLOPE, FINAL, SAFE start at the (shortened) HP3
        gnc_v3_copy(cfg.guid.hp_m[3], w->x);
        w->t = short_plan.leg_epoch_s - 601.0;
        break;
    }
}

static int record(unsigned m, unsigned window)
{
    if (reset() != 0) {
        return -1;
    }
    world_t w;
    scenario_start(m, &w);
    recording_t *r = &rec[m];
    r->count = 0U;
    r->window_start = 0U;
    r->out_hash = 0.0;
    bool in_mode = false;
    gnc_mission_output_t out;
    const bool safe = bench_modes[m].mode == GNC_MODE_SAFE;
    while (r->count < MAX_RECORD) {
        gnc_mission_input_t *in = &r->in[r->count];
        world_measure(&w, in);
        if (safe && !in_mode && (st.modes.mode == GNC_MODE_GLIDESLOPE) && (w.t > short_plan.leg_epoch_s + 60.0)) {
            in->command = (uint8_t)GNC_CMD_ABORT;
            in->command_seq = 1U;
            in->command_fresh = true;
        }
        gnc_mission_update(&cfg, &st, in, &out);
        r->out_hash += out_sum(&out);
        r->count++;
        if (!in_mode && (out.mode == (uint8_t)bench_modes[m].mode)) {
            in_mode = true;
            r->window_start = r->count - 1U;
        }
        if (in_mode && (r->count - r->window_start >= window)) {
            return 0;
        }
        world_advance(&w, &out);
    }
    fprintf(stderr, "gnc_bench: mode %s not reached in %u cycles\n", bench_modes[m].name, MAX_RECORD);
    return -1;
}

// CPU time of this thread: the cycle's own cost, without the preemption a shared 2-core machine adds
// (wall-clock maxima there are scheduler artefacts of ~10 ms).
static double cpu_us(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec * 1e-3;
}

typedef struct {
    unsigned long heap_calls;
    uint64_t arena_requests;
    bool identical;
    unsigned cycles_in_mode;
} replay_result_t;

// Replays recording m; times (or, under callgrind, dumps) the window cycles.
static int replay(unsigned m, bool callgrind, replay_result_t *res)
{
    if (reset() != 0) {
        return -1;
    }
    const recording_t *r = &rec[m];
    const uint64_t arena0 = gnc_arena_stats(&arena).requests;
    heap_calls = 0UL;
    double hash = 0.0;
    gnc_mission_output_t out;
    unsigned in_mode = 0U;
    char label[64];
    heap_counting = 1;
    for (unsigned k = 0U; k < r->count; k++) {
        const bool timed = k >= r->window_start;
        if (timed && callgrind) {
            CALLGRIND_ZERO_STATS;
        }
        const double t0 = (timed && !callgrind) ? cpu_us() : 0.0;
        gnc_mission_update(&cfg, &st, &r->in[k], &out);
        if (timed && callgrind) {
            heap_counting = 0;
            (void)snprintf(label, sizeof(label), "%s:%u", bench_modes[m].name, k - r->window_start);
            CALLGRIND_DUMP_STATS_AT(label);
            heap_counting = 1;
        } else if (timed) {
            cycle_us[m][k - r->window_start] = cpu_us() - t0;
        } else {
            // warm-up cycle: run, not measured
        }
        in_mode += (timed && (out.mode == (uint8_t)bench_modes[m].mode)) ? 1U : 0U;
        hash += out_sum(&out);
    }
    heap_counting = 0;
    res->heap_calls = heap_calls;
    res->arena_requests = gnc_arena_stats(&arena).requests - arena0;
    res->identical = hash == r->out_hash;
    res->cycles_in_mode = in_mode;
    return 0;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a;
    const double y = *(const double *)b;
    return (x > y) - (x < y);
}

// ---- callgrind: run ourselves under valgrind, read the per-cycle dumps ----
static int run_callgrind(const char *self, unsigned window, const char *dir)
{
    char out_arg[512];
    char win[32];
    (void)snprintf(out_arg, sizeof(out_arg), "--callgrind-out-file=%s/cg.out", dir);
    (void)snprintf(win, sizeof(win), "%u", window);
    const pid_t pid = fork();
    if (pid < 0) {
        return -1;
    }
    if (pid == 0) {
        if (freopen("/dev/null", "w", stderr) == NULL) {  // valgrind's own report is not wanted
            _exit(126);
        }
        char *argv[] = {"valgrind", "--tool=callgrind", out_arg, "--dump-instr=no", "--dump-line=no",
                        (char *)self, "--callgrind-child", (char *)dir, "--cycles", win, NULL};
        execvp("valgrind", argv);
        _exit(127);
    }
    int status = 0;
    if (waitpid(pid, &status, 0) < 0) {
        return -1;
    }
    return (WIFEXITED(status) && (WEXITSTATUS(status) == 0)) ? 0 : -1;
}

// Reads every dump in dir; instr_max[m] = largest "summary:" whose trigger names mode m.
static unsigned read_dumps(const char *dir, unsigned long long instr_max[MODES], unsigned long long instr_sum[MODES],
                           unsigned count[MODES])
{
    unsigned files = 0U;
    char path[600];
    char line[512];
    for (unsigned n = 1U; n < 100000U; n++) {
        (void)snprintf(path, sizeof(path), "%s/cg.out.%u", dir, n);
        FILE *f = fopen(path, "r");
        if (f == NULL) {
            break;
        }
        files++;
        int mode = -1;
        unsigned long long ir = 0ULL;
        while (fgets(line, sizeof(line), f) != NULL) {
            const char *trig = strstr(line, "Client Request: ");
            if ((strncmp(line, "desc: Trigger:", 14) == 0) && (trig != NULL)) {
                for (unsigned m = 0U; m < MODES; m++) {
                    const size_t len = strlen(bench_modes[m].name);
                    const char *name = trig + 16;
                    if ((strncmp(name, bench_modes[m].name, len) == 0) && (name[len] == ':')) {
                        mode = (int)m;
                    }
                }
            } else if (strncmp(line, "summary:", 8) == 0) {
                ir = strtoull(line + 8, NULL, 10);
            } else {
                // other callgrind records
            }
        }
        (void)fclose(f);
        (void)remove(path);
        if (mode >= 0) {
            instr_max[mode] = (ir > instr_max[mode]) ? ir : instr_max[mode];
            instr_sum[mode] += ir;
            count[mode]++;
        }
    }
    return files;
}

static int child_main(const char *dir, unsigned window)
{
    (void)dir;
    for (unsigned m = 0U; m < MODES; m++) {
        replay_result_t res;
        if ((record(m, window) != 0) || (replay(m, true, &res) != 0)) {
            return 1;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    bool json = false;
    bool use_callgrind = true;
    unsigned window = 400U;
    unsigned cg_window = 100U;
    const char *child_dir = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--json") == 0) {
            json = true;
        } else if (strcmp(argv[i], "--no-callgrind") == 0) {
            use_callgrind = false;
        } else if ((strcmp(argv[i], "--cycles") == 0) && (i + 1 < argc)) {
            window = (unsigned)strtoul(argv[++i], NULL, 10);
            cg_window = (window < cg_window) ? window : cg_window;
        } else if ((strcmp(argv[i], "--callgrind-child") == 0) && (i + 1 < argc)) {
            child_dir = argv[++i];
        } else {
            fprintf(stderr, "usage: gnc_bench [--json] [--cycles N (1..%u)] [--no-callgrind]\n", MAX_WINDOW);
            return 2;
        }
    }
    if ((window == 0U) || (window > MAX_WINDOW)) {
        fprintf(stderr, "gnc_bench: --cycles must be 1..%u\n", MAX_WINDOW);
        return 2;
    }
    configure();
    if (!gnc_arena_init(&arena, arena_buf, sizeof(arena_buf)) || (gnc_arena_install(&arena) != GNC_ARENA_INSTALL_OK)) {
        fprintf(stderr, "gnc_bench: arena set-up failed\n");
        return 1;
    }
    if (child_dir != NULL) {
        return child_main(child_dir, window);
    }
    replay_result_t res[MODES];
    double med[MODES];
    double mx[MODES];
    for (unsigned m = 0U; m < MODES; m++) {
        if ((record(m, window) != 0) || (replay(m, false, &res[m]) != 0)) {
            return 1;
        }
        qsort(cycle_us[m], window, sizeof(double), cmp_double);
        med[m] = cycle_us[m][window / 2U];
        mx[m] = cycle_us[m][window - 1U];
    }
    unsigned long long imax[MODES] = {0ULL};
    unsigned long long isum[MODES] = {0ULL};
    unsigned icount[MODES] = {0U};
    bool have_instr = false;
    if (use_callgrind) {
        char dir[] = "/tmp/gnc_bench.XXXXXX";
        if (mkdtemp(dir) != NULL) {
            char self[4096];
            const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1U);  // resolved before exec:
            self[(n > 0) ? (size_t)n : 0U] = '\0';  // under valgrind /proc/self/exe is valgrind itself
            have_instr = (n > 0) && (run_callgrind(self, cg_window, dir) == 0) &&
                         (read_dumps(dir, imax, isum, icount) > 0U);
            (void)rmdir(dir);
        }
        if (!have_instr) {
            fprintf(stderr, "gnc_bench: callgrind run failed (is valgrind installed?); instructions_max = null\n");
        }
    }
    int rc = 0;
    printf(json ? "{\n  \"tool\": \"gnc_bench\",\n  \"cycles_per_mode\": %u,\n  \"callgrind_cycles_per_mode\": %u,\n"
                  "  \"modes\": {\n"
                : "gnc_bench: %u timed cycles per mode, %u under callgrind\n",
           window, use_callgrind ? cg_window : 0U);
    for (unsigned m = 0U; m < MODES; m++) {
        rc |= (res[m].identical && (res[m].heap_calls == 0UL)) ? 0 : 1;
        char instr[64];
        char instr_mean[64];
        if (have_instr && (icount[m] > 0U)) {
            (void)snprintf(instr, sizeof(instr), "%llu", imax[m]);
            (void)snprintf(instr_mean, sizeof(instr_mean), "%llu", isum[m] / icount[m]);
        } else {
            (void)snprintf(instr, sizeof(instr), "null");
            (void)snprintf(instr_mean, sizeof(instr_mean), "null");
        }
        if (json) {
            printf("    \"%s\": {\"cycle_us_median\": %.2f, \"cycle_us_max\": %.2f, \"instructions_max\": %s, "
                   "\"instructions_mean\": %s, \"heap_allocs_after_init\": %lu, \"arena_requests_after_init\": %llu, "
                   "\"cycles_in_mode\": %u, \"replay_identical\": %s}%s\n",
                   bench_modes[m].name, med[m], mx[m], instr, instr_mean, res[m].heap_calls,
                   (unsigned long long)res[m].arena_requests, res[m].cycles_in_mode,
                   res[m].identical ? "true" : "false", (m + 1U < MODES) ? "," : "");
        } else {
            printf("  %-10s median %8.2f us  max %8.2f us  instr max %s  heap %lu  arena %llu  in-mode %u/%u%s\n",
                   bench_modes[m].name, med[m], mx[m], instr, res[m].heap_calls,
                   (unsigned long long)res[m].arena_requests, res[m].cycles_in_mode, window,
                   res[m].identical ? "" : "  REPLAY DIFFERS");
        }
    }
    if (json) {
        printf("  }\n}\n");
    }
    return rc;
}
