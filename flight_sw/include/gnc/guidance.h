/// @file guidance.h
/// Hold-point sequencer and translational guidance: HP0..HP4 of [B21] §7, two-impulse transfers and
/// the glideslope plan from the constant tables, station keeping, the SAFE retreat, arrival and
/// berthing checks. The mode manager (gnc/modes.h) decides the mode; this module executes it and
/// raises the progress events the manager needs. The final approach (FINAL) is flown by the SDRE
/// (gnc/sdre.h) in the mission composition; here FINAL only checks the berthing conditions.
///
/// Command: an acceleration in LVLH [m/s^2], to be applied over the next control period.
/// Impulses are executed as finite burns at the acceleration limit: each cycle commands
/// a = dv_rem / dt, scaled down so that no axis exceeds a_max (the direction is kept, so a burn
/// costs |dv| like the impulse), and subtracts a dt from dv_rem (open loop on the commanded
/// acceleration; the navigation filter sees the same acceleration as its input).
///
/// Per mode (on entry, then every cycle):
///   HOLD AT_HP      target = the current hold point. Entered from INIT: the nearest of HP0..HP3.
///   HOLD IN_PLACE   target = the estimate at entry; the next hold point of the interrupted leg is
///                   remembered for a resume.
///   HOLD RESUME     target = that next hold point (reached by the station-keeping law).
///     Station keeping (all modes of HOLD): with e = rho - target and the box b = max(box_min_m,
///     box_frac |target|) + 3 sigma_pos, v_des = -sat(kp dz(e, b), v_max) per axis (dz: the part of e
///     outside the box) and a = sat(kv (v_des - rho_dot), a_max), commanded only on the axes where
///     |v_des - rho_dot| > v_deadband_mps + 3 sigma_vel (otherwise 0: no chasing navigation noise).
///     The law's reach per axis r_i = b_i + (v_deadband_mps + 3 sigma_vel,i) / kp: at rest it leaves
///     the chaser anywhere in |e_i| <= r_i (gnc_guid_hold_reach). Arrived = |e| <= max(arrive_min_m,
///     arrive_frac |target|, |r|) + 3 |sigma_pos| and |rho_dot| <= max(arrive_vel_mps, |band|) +
///     3 |sigma_vel| (gnc_guid_arrival_tolerance): what the filter cannot resolve and what the hold law
///     does not correct are not asked for, so a chaser the law leaves alone is always arrived (at HP3
///     the reach, 2.3 + 2.2 m per axis, is wider than 5 % of the range; at 50 km the ISL leaves a
///     velocity uncertainty of cm/s after an hour of hold).
///     Nav ready = the velocity uncertainty |sigma_vel| <= depart_sigma_vel_mps (the open-loop legs
///     fly on the estimate at departure). Departure due = at a hold point, arrived, nav ready,
///     t >= planned departure of that HP and at least hold_min_s since the hold began. A ground GO
///     before nav ready is rejected (gnc/modes.h).
///   TRANSFER        leg HPk -> HPk+1 of the transfer table (k = 0..2), x0 = the estimate at entry:
///                     d1 = y_rho_inv (rho_f - X_rho x0) at once; at t0 + duration:
///                     d2 = rhodot_f - rho_dot (the estimate then, which nulls the arrival velocity).
///                   Leg complete when the second burn is done; the arrival error against HPk+1 is
///                   checked then (counted ok / missed) and the hold point becomes HPk+1.
///                   Mid-course corrections (TCM) in the coast, at t_i = t0 + mcc_frac[i] duration
///                   (i < GNC_MCC_MAX, increasing fractions; 0 = no further opportunity):
///                     Phi = Phi(tf, t_i) = exp(A tau), tau = tf - t_i, A the ELERM state matrix of
///                     the current ephemeris (input elerm_a) held over the rest of the leg, built by
///                     the CAM's propagation (gnc_cam_transition, sub-steps <= mcc_substep_max_s)
///                     from t_i - mcc_lead_s on, at most GNC_MCC_SQUARINGS_PER_CYCLE squarings per
///                     cycle (ground study: holding A leaves < 1 % of the corrected miss on every
///                     leg from 30 % of the way on);
///                     at the first cycle t >= t_i with Phi ready, from the estimate x then (Phi
///                     advanced by the late part t - t_i with the same series):
///                       e  = Phi_rr rho + Phi_rv rho_dot - rho_f   (predicted arrival error)
///                       dv = -Phi_rv^-1 e                          (nulls it: a targeting solve)
///                     flown like the transfer impulses if |dv| >= mcc_dv_min_mps (else skipped,
///                     counted); it needs the estimate ready, |sigma_pos| <= mcc_sigma_pos_frac |rho|
///                     and |sigma_vel| <= mcc_sigma_vel_mps, and a usable ephemeris when the
///                     preparation starts: otherwise the opportunity is passed to the next one
///                     (counted by reason). The second burn (rhodot_f - rho_dot at tf) is unchanged.
///                     Each opportunity's outcome is kept (gnc_guid_mcc_record).
///   GLIDESLOPE      the HP3 -> hand-over plan, closed-loop node targeting at node k (time t0 + t_k):
///                     dv = phi_rv_inv[k] (rho_{k+1} - phi_rr[k] rho) - rho_dot   (k < N),
///                     dv = v_final - rho_dot                                     (k = N),
///                   components below gls_dv_deadband_mps dropped (below the impulse bit).
///                   Plan complete when the last burn is done; the hold point becomes HP4.
///   FINAL           no command here (SDRE); berthed when |rho - berth_l| <= berth_pos_tol_m and
///                   |rho_dot| <= berth_vel_tol_mps.
///   SAFE RETREAT    one burn dv = (-retreat_speed, 0, 0) - rho_dot at entry, then coast.
///   SAFE CAM        the burn cam_dv_mps planned by the mission (gnc/cam.h) at entry (or when the
///                   action changes to CAM), flown like an impulse; then coast on the passively safe
///                   drift until the estimate is usable and the range is at least cam_hold_range_m,
///                   where station keeping (the HOLD law) holds that point until the ground acts.
///   SAFE STOP, INIT, BERTHED: no command.
/// A leg started after its planned epoch flies with the planned transition data (the error grows
/// with the delay; counted as a late start).
#ifndef GNC_GUIDANCE_H
#define GNC_GUIDANCE_H

#include <stdbool.h>
#include <stdint.h>

#include "gnc/modes.h"
#include "glideslope_table.h"
#include "transfer_table.h"

#define GNC_HP_COUNT 5U  ///< HP0..HP4 (HP4 = berthing)
#define GNC_MCC_MAX 2U   ///< mid-course correction opportunities per transfer leg
#define GNC_MCC_SQUARINGS_PER_CYCLE 2U  ///< STM preparation: squarings (6 x 6 products) per cycle
#define GNC_MCC_SQUARINGS_MAX 20U       ///< bound on the squarings of one preparation
/// Bound on the 6 x 6 products of the corrections in one cycle (the first chunk of a preparation
/// is the series, 2 products, plus its squarings; the solve advances Phi by the late part: 3).
#define GNC_MCC_PRODUCTS_MAX (GNC_MCC_SQUARINGS_PER_CYCLE + 5U)

/// Outcome of one mid-course correction opportunity.
typedef enum {
    GNC_MCC_PENDING = 0,         ///< not reached yet (or no leg flown)
    GNC_MCC_EXECUTED = 1,        ///< computed and flown
    GNC_MCC_SKIPPED_SMALL = 2,   ///< computed, below mcc_dv_min_mps: not flown
    GNC_MCC_SKIPPED_NAV = 3,     ///< estimate not ready (covariance bounds): left to the next one
    GNC_MCC_SKIPPED_MODEL = 4,   ///< no usable ephemeris (or a singular Phi_rv): left to the next one
    GNC_MCC_UNUSED = 5           ///< fraction 0: no opportunity configured
} gnc_mcc_status_t;

/// Record of one opportunity.
typedef struct {
    gnc_mcc_status_t status;
    double t_s;                  ///< time it was decided [s]
    double dv_mps[3];            ///< the correction (computed; flown if EXECUTED), LVLH [m/s]
    double miss_m;               ///< predicted arrival error it nulls |e| [m]
} gnc_mcc_record_t;

/// Configuration. SI units, LVLH.
typedef struct {
    double hp_m[GNC_HP_COUNT][3];          ///< hold points [m] ([B21] §7)
    double hp_depart_s[GNC_HP_COUNT - 1U]; ///< planned departure from HP0..HP3 after the epoch [s]
    const gnc_xfer_leg_t *legs;            ///< GNC_XFER_LEG_COUNT legs HP0->HP1->HP2->HP3
    const gnc_gls_plan_t *plan;            ///< HP3 -> hand-over glideslope plan
    double dt_s;                           ///< control period the command is applied over [s]
    double accel_max_mps2;                 ///< burn and station-keeping acceleration limit per axis [m/s^2]
    double box_frac;                       ///< station-keeping box, fraction of the HP range [-]
    double box_min_m;                      ///< smallest box half-width [m]
    double arrive_frac;                    ///< arrival position tolerance, fraction of the HP range [-]
    double arrive_min_m;                   ///< smallest arrival position tolerance [m]
    double arrive_vel_mps;                 ///< arrival speed tolerance [m/s]
    double kp_per_s;                       ///< station keeping: velocity demand per metre outside the box [1/s]
    double v_max_mps;                      ///< station keeping: speed limit [m/s]
    double kv_per_s;                       ///< station keeping: acceleration per m/s of velocity error [1/s]
    double v_deadband_mps;                 ///< station keeping: velocity-error dead band [m/s]
    double hold_min_s;                     ///< shortest hold before an automatic departure [s]
    double gls_dv_deadband_mps;            ///< glideslope: smaller dv components are not flown [m/s]
    double berth_rho_m[3];                 ///< chaser CoM w.r.t. target CoM when berthed [m]
    double depart_sigma_vel_mps;           ///< departure needs |sigma_vel| below this [m/s]
    double berth_pos_tol_m;                ///< berthing: position tolerance [m]
    double berth_vel_tol_mps;              ///< berthing: speed tolerance [m/s]
    double retreat_speed_mps;              ///< SAFE retreat speed along -V-bar [m/s]
    double mcc_frac[GNC_MCC_MAX];          ///< corrections at these fractions of a leg, increasing in
                                           ///< (0, 1); 0 = none from there on [-]
    double mcc_dv_min_mps;                 ///< smaller corrections are not flown [m/s]
    double mcc_sigma_pos_frac;             ///< readiness: |sigma_pos| <= this x range [-]
    double mcc_sigma_vel_mps;              ///< readiness: |sigma_vel| <= this [m/s]
    double mcc_lead_s;                     ///< the STM preparation starts this long before [s]
    double mcc_substep_max_s;              ///< longest series sub-step of the STM [s]
} gnc_guid_config_t;

/// Inputs of one cycle.
typedef struct {
    double t_s;                 ///< tick time [s]
    gnc_mode_t mode;            ///< from the mode manager, this cycle
    bool entered;               ///< the mode changed this cycle
    gnc_hold_kind_t hold_kind;
    gnc_safe_action_t safe_action;
    double x[6];                ///< estimate [rho m, rho_dot m/s], LVLH
    double sigma[6];            ///< its 1-sigma per component (sqrt of the covariance diagonal) [m, m/s]
    bool nav_usable;            ///< false: no command is computed (0)
    double cam_dv_mps[3];       ///< SAFE CAM: the planned burn, LVLH [m/s] (used when the action starts)
    double cam_hold_range_m;    ///< SAFE CAM: hold at the first usable estimate beyond this range [m]
    double berth_l_m[3];        ///< FINAL: this cycle's berthing point, LVLH [m] (berth_rho_m turned with
                                ///< the estimated target attitude, gnc/mission.h)
    double elerm_a[36];         ///< TRANSFER: ELERM state matrix of the current ephemeris (row-major)
    bool elerm_valid;           ///< elerm_a comes from a usable ephemeris (else no correction is prepared)
} gnc_guid_input_t;

/// Outputs of one cycle.
typedef struct {
    double accel_mps2[3];       ///< commanded acceleration, LVLH [m/s^2]
    double target_m[3];         ///< current hold target (HOLD) or aim point (TRANSFER, GLIDESLOPE) [m]
    uint32_t hp_index;          ///< current / destination hold point
    bool burn_active;           ///< an impulse is being executed
    bool at_hp_arrived;         ///< holding at a hold point and arrived
    bool nav_ready;             ///< HOLD: the estimate is good enough to depart on (see depart_sigma_vel_mps)
    bool off_hp_hold;           ///< holding off a hold point
    bool departure_due;
    bool leg_complete;
    bool plan_complete;
    bool berthed;
    bool cam_holding;           ///< SAFE CAM: holding at the point reached after the burn
    double arrival_error_m;     ///< |rho - target| in HOLD, or at the last arrival [m]
    bool mcc_burn;              ///< a mid-course correction was started this cycle
    uint32_t mcc_products;      ///< 6 x 6 products the corrections used this cycle (<= GNC_MCC_PRODUCTS_MAX)
} gnc_guid_output_t;

/// Counters since gnc_guid_reset().
typedef struct {
    uint32_t legs_started;
    uint32_t legs_late;          ///< started more than 60 s after the planned epoch
    uint32_t arrivals_ok;        ///< leg ends inside the arrival tolerance
    uint32_t arrivals_missed;
    uint32_t burns;              ///< impulses commanded
    uint32_t gls_nodes;          ///< glideslope nodes executed
    uint32_t no_estimate_cycles; ///< cycles with a mode that needs an estimate but none usable
    uint32_t mcc_computed;       ///< mid-course corrections solved
    uint32_t mcc_executed;       ///< ... and flown
    uint32_t mcc_skipped_small;  ///< ... below the threshold
    uint32_t mcc_skipped_nav;    ///< opportunities passed on: estimate not ready
    uint32_t mcc_skipped_model;  ///< opportunities passed on: no ephemeris or singular Phi_rv
} gnc_guid_counters_t;

/// State; private.
typedef struct {
    uint32_t hp;
    uint32_t resume_hp;
    bool on_hp;
    bool cam_holding;            ///< SAFE CAM: the burn is done and the hold point taken
    double target[3];
    double t_hold_start_s;
    double t0_s;                 ///< leg or plan start [s]
    uint32_t leg;
    uint32_t stage;              ///< TRANSFER: 0 burn 1, 1 coast, 2 burn 2, 3 done; GLIDESLOPE: next node
    bool burning;
    double dv_rem[3];
    gnc_mode_t mode_prev;        ///< mode of the previous cycle
    gnc_mode_t entry_from;       ///< mode left at the pending entry
    bool entry_pending;          ///< a mode entry waits for a usable estimate
    double last_arrival_error_m;
    uint32_t mcc_next;           ///< next correction opportunity of the leg
    uint32_t mcc_sq_left;        ///< squarings still to do for its Phi
    bool mcc_prepping;           ///< Phi being built
    bool mcc_ready;              ///< Phi built for the horizon mcc_tau_s
    double mcc_tau_s;            ///< horizon of mcc_phi: tf - the planned correction time [s]
    double mcc_a[36];            ///< the state matrix it is built from
    double mcc_phi[36];
    gnc_mcc_record_t mcc[GNC_XFER_LEG_COUNT][GNC_MCC_MAX];
    gnc_guid_counters_t counters;
} gnc_guid_state_t;

/// Defaults: [B21] §7 hold points, the generated transfer and glideslope tables (departure epochs
/// from them), dt 0.5 s, a_max 0.02 m/s^2 (20 N on 1000 kg), box 2 % (>= 1 m), arrival 5 % (>= 2 m)
/// and 5 mm/s, kp 1/1000 s, v_max 0.5 m/s, kv 0.1/s, dead band 2 mm/s, hold >= 600 s, glideslope dead
/// band 1e-4 m/s, berth at rho = (-2.9, 0, 0) m (target port -2.5 m, chaser port +0.4 m on the x axes)
/// within 0.05 m and 0.005 m/s (half the capture criteria), retreat 0.1 m/s; mid-course corrections
/// at 50 % and 90 % of each leg, not flown below 5e-4 m/s (five 10 N x 10 ms impulse bits on
/// 1000 kg), ready with |sigma_pos| <= 1 % of the range and |sigma_vel| <= 3 mm/s (the departure
/// bound), prepared 60 s ahead with sub-steps <= 18.75 s (the CAM's h / 32).
gnc_guid_config_t gnc_guid_config_default(void);

/// True if the config is usable (tables present, gains and limits positive and finite).
bool gnc_guid_config_ok(const gnc_guid_config_t *cfg);

/// Clears the state (hold point 0, no leg).
void gnc_guid_reset(gnc_guid_state_t *st);

/// One cycle. `cfg` must pass gnc_guid_config_ok (asserted).
void gnc_guid_update(const gnc_guid_config_t *cfg, gnc_guid_state_t *st, const gnc_guid_input_t *in,
                     gnc_guid_output_t *out);

/// The station-keeping law's dead band at a target `range_m` from the target with the estimate's 1-sigma
/// `sigma` (position then velocity, m and m/s): per axis the reach reach_m = box + vdb / kp [m] (the
/// farthest error the law leaves unforced at rest) and the velocity-error band vdb_mps [m/s].
void gnc_guid_hold_reach(const gnc_guid_config_t *cfg, double range_m, const double sigma[6], double reach_m[3],
                         double vdb_mps[3]);

/// The HOLD arrival tolerances (file comment): position *pos_m [m] and speed *vel_mps [m/s], never
/// tighter than the hold law's own dead band (gnc_guid_hold_reach) plus 3 sigma.
void gnc_guid_arrival_tolerance(const gnc_guid_config_t *cfg, double range_m, const double sigma[6], double *pos_m,
                                double *vel_mps);

/// First impulse of a transfer leg for the departure state x0 (table formula, see the file comment).
void gnc_guid_transfer_dv1(const gnc_xfer_leg_t *leg, const double x0[6], double dv1[3]);

/// Glideslope node-targeting impulse at node k for the state x (see the file comment).
void gnc_guid_gls_dv(const gnc_gls_plan_t *plan, uint32_t k, const double x[6], double dv[3]);

/// Approach-cone function of [B21] A34, l = -rho_T . p + |rho| cos(beta) = rho_T,x + |rho| cos(beta),
/// with rho_T = R_tl(q_t/l) rho and p = [-1, 0, 0] in target axes; l > 0 is outside the cone.
double gnc_guid_cone_l(const double rho_m[3], const double q_t_l[4], double cos_beta);

/// Counters since the last reset.
gnc_guid_counters_t gnc_guid_counters(const gnc_guid_state_t *st);

/// Record of correction opportunity k of transfer leg `leg` (the last time that leg was flown);
/// PENDING for out-of-range indices.
gnc_mcc_record_t gnc_guid_mcc_record(const gnc_guid_state_t *st, uint32_t leg, uint32_t k);

/// The targeting solve of one correction: with Phi = Phi(tf, t) (6 x 6, row-major) and the state x at
/// t, e = Phi_rr rho + Phi_rv rho_dot - rho_f and dv = -Phi_rv^-1 e. Returns false (dv = 0) if
/// Phi_rv is singular. `miss_m` (may be NULL) receives |e|.
bool gnc_guid_mcc_dv(const double phi[36], const double x[6], const double rho_f_m[3], double dv_mps[3],
                     double *miss_m);

#endif
