// Golden SDRE replay shared by test_sdre.c and gen_sdre_expected.c (header-only, static functions).
// Include after sdre_golden_inputs.h and gnc/sdre.h; the arena must be installed.
#ifndef SDRE_GOLDEN_REPLAY_H
#define SDRE_GOLDEN_REPLAY_H

#include <stdbool.h>
#include <string.h>

#include "gnc/sdre.h"

/// Outputs recorded per cycle: u[6], iterations, solver status.
#define SDRE_GOLDEN_OUT 8U

static void sdre_golden_row(unsigned k, gnc_sdre_inputs_t *in)
{
    const double *r = sdre_golden_inputs[k];
    memcpy(in->rho_m, &r[0], 3U * sizeof(double));
    memcpy(in->rho_dot_mps, &r[3], 3U * sizeof(double));
    memcpy(in->q_err, &r[6], 4U * sizeof(double));
    memcpy(in->omega_radps, &r[10], 3U * sizeof(double));
    memcpy(in->omega_li_radps, &r[13], 3U * sizeof(double));
    memcpy(in->omega_li_dot_radps2, &r[16], 3U * sizeof(double));
    memcpy(in->r_target_moon_m, &r[19], 3U * sizeof(double));
    memcpy(in->r_earth_moon_m, &r[22], 3U * sizeof(double));
    memcpy(in->q_tl, &r[25], 4U * sizeof(double));
}

/// Resets at cycle 0 (the nominal point), replays every cycle; false if any cycle did not converge.
static bool sdre_golden_replay(gnc_sdre_state_t *st, double *out)
{
    const gnc_sdre_config_t cfg = gnc_sdre_config_default();
    gnc_sdre_inputs_t in;
    sdre_golden_row(0U, &in);
    if (gnc_sdre_reset(&cfg, st, &in) != GNC_SDRE_RESET_OK) {
        return false;
    }
    bool all = true;
    for (unsigned k = 0U; k < SDRE_GOLDEN_CYCLES; k++) {
        gnc_sdre_output_t o;
        sdre_golden_row(k, &in);
        gnc_sdre_update(&cfg, st, &in, &o);
        memcpy(&out[k * SDRE_GOLDEN_OUT], o.u, GNC_SDRE_NU * sizeof(double));
        out[k * SDRE_GOLDEN_OUT + 6U] = (double)o.iterations;
        out[k * SDRE_GOLDEN_OUT + 7U] = (double)o.solver_status;
        all = all && (o.solver_status == GNC_RICCATI_CONVERGED) && !o.fault;
    }
    return all;
}

#endif
