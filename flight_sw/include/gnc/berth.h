/// @file berth.h
/// The last metres of FINAL: a gate short of contact, the closing, and the berthing decision.
///
/// Why: the SDRE regulates to the berthing point and creeps into it (its position loop has a
/// ~20 s time constant), so the ports touched at an arbitrary phase of the target's attitude
/// limit cycle and of the chaser's own attitude tracking, and stayed touching for minutes while
/// the relative attitude or rate wandered out of the criteria (docs/validation.md §10: every
/// failure of final_approach_mc was the relative attitude or rate at contact). This module makes
/// contact a deliberate, short event:
///
///   APPROACH  the regulation point is the gate, `gate_standoff_m` behind the berthing point on the
///             docking axis (p = -x of the target body). When the estimate is at the gate (position
///             within `gate_pos_tol_m`, speed within `gate_vel_tol_mps`) and the tracking errors of the
///             relative attitude and rate are inside the hold limits (criterion - pause_k sigma), all
///             for `gate_dwell_cycles` in a row:
///   CLOSING   the mission flies the velocity `close_speed_mps` toward the berthing point (its closing
///             law replaces the SDRE's translation), so that contact happens at that speed, not at
///             the end of an asymptotic creep. While the tracking error of the relative attitude or
///             rate exceeds criterion - pause_k sigma the speed is 0 (the chaser holds) -- except in
///             the last `commit_m` before the berthing point, inside the navigation's uncertainty of
///             where contact is: there it goes on. The velocity is aimed at a point `close_lead_m`
///             past the berthing point: an estimate a few mm ahead of the truth must not turn the
///             velocity around short of the port (it did: 1.2 % of final_approach_mc timed out 1-4 mm
///             short, docs/validation.md §10).
///   BERTHED   at the docking mechanism's contact indication (soft capture, ICD DOCK_STATUS), at
///             once: no force and no torque from this cycle on (`stop`). Without that indication
///             (frame lost, mechanism silent) the estimate decides, as before the gate existed: at
///             the berthing point within `berth_pos_tol_m`, slower than `berth_vel_tol_mps`, the
///             attitude and rate inside the decision limits (criterion - margin_k sigma), all for
///             `berth_dwell_cycles`.
///
/// Limits of the relative attitude and rate (the margin for the estimate's noise): the judged
/// criteria are on the TRUE relative attitude and rate; the flight knows its error w.r.t. the
/// ESTIMATED target attitude (the tracking error, as the SDRE's inputs form it) and the estimate's own
/// 1-sigma per axis (gnc/target_att.h: derived from the WAC's 5 deg bound and the target-motion
/// model). The true error is the tracking error plus the estimate's error, a 3-D Gaussian of that
/// sigma in a random direction. The limit is criterion - margin_k * sigma: with margin_k = 2.9 a
/// tracking error AT the limit leaves the criterion with probability ~1 % (docs/gnc.md §3.2 gives
/// the computation); a smaller tracking error much less. A limit <= 0 (an estimate too uncertain
/// for the criterion) keeps the gate shut.
///
/// Basilisk style: const config (SI units), caller-owned state, reset then one update per FINAL
/// cycle. Pure logic: no clock (dt from the config), no allocation, bounded work.
#ifndef GNC_BERTH_H
#define GNC_BERTH_H

#include <stdbool.h>
#include <stdint.h>

/// Configuration. SI units.
typedef struct {
    double dt_s;                ///< control period [s] (> 0)
    double gate_standoff_m;     ///< gate distance before the berthing point, on the docking axis [m] (> 0)
    double gate_pos_tol_m;      ///< at the gate: estimated distance to it below this... [m] (> 0)
    double gate_vel_tol_mps;    ///< ...and estimated speed below this [m/s] (> 0)
    uint32_t gate_dwell_cycles; ///< gate conditions held this many cycles before closing [-] (>= 1)
    double close_speed_mps;     ///< speed of the regulation point while closing [m/s] (> 0)
    double close_lead_m;        ///< the closing flies toward a point this far PAST the berthing point on
                                ///< the docking axis, so that it never stops short of the port [m] (> 0)
    double commit_m;            ///< within this of the berthing point the closing no longer stops [m] (>= 0)
    double att_tol_rad;         ///< judged criterion on the relative attitude [rad] (> 0)
    double rate_tol_radps;      ///< judged criterion on the relative rate [rad/s] (> 0)
    double margin_k;            ///< limits = criterion - margin_k * sigma of the estimate [-] (>= 0)
    double pause_k;             ///< closing stops beyond criterion - pause_k * sigma [-] (0..margin_k)
    double berth_pos_tol_m;     ///< without a contact indication: at the berthing point within this... [m]
    double berth_vel_tol_mps;   ///< ...slower than this... [m/s]
    uint32_t berth_dwell_cycles;///< ...held this many cycles [-] (>= 1)
} gnc_berth_config_t;

typedef enum {
    GNC_BERTH_APPROACH = 0,     ///< to the gate
    GNC_BERTH_CLOSING = 1,      ///< gate passed: the regulation point moves in
    GNC_BERTH_BERTHED = 2       ///< contact declared (terminal until reset)
} gnc_berth_phase_t;

/// Counters since reset.
typedef struct {
    uint32_t gate_cycles;       ///< cycles in APPROACH
    uint32_t closing_cycles;    ///< cycles in CLOSING
    uint32_t paused_cycles;     ///< CLOSING cycles with the point stopped (attitude or rate outside)
    uint32_t by_contact;        ///< berthed on the contact indication (0 or 1)
    uint32_t by_estimate;       ///< berthed on the estimate (0 or 1)
} gnc_berth_counters_t;

/// State; private. Use gnc_berth_reset.
typedef struct {
    gnc_berth_phase_t phase;
    double standoff_m;          ///< the regulation point's distance before the berthing point [m]
    uint32_t dwell;             ///< consecutive cycles inside the current phase's conditions
    gnc_berth_counters_t counters;
} gnc_berth_state_t;

/// Inputs of one cycle. Relative to the berthing point, in target axes (x on the docking axis,
/// the chaser approaching from -x).
typedef struct {
    double rel_t_m[3];          ///< estimated chaser CoM minus berthing point, target axes [m]
    double rel_dot_t_mps[3];    ///< its rate, target axes [m/s]
    double att_err_rad;         ///< tracking: angle of the attitude error w.r.t. the estimated target [rad]
    double rate_err_radps;      ///< tracking: |w_c/l - w^_t/l| [rad/s]
    double tgt_sigma_rad;       ///< target-attitude estimate, 1 sigma per axis [rad]
    double tgt_sigma_radps;     ///< its rate, 1 sigma per axis [rad/s]
    bool tgt_valid;             ///< the target estimate is usable (else the limits are 0: no closing)
    bool contact_valid;         ///< the docking mechanism's indication arrived this cycle...
    bool contact;               ///< ...and reports contact (soft capture)
} gnc_berth_input_t;

/// Outputs of one cycle.
typedef struct {
    gnc_berth_phase_t phase;
    double standoff_m;          ///< regulation point = berthing point + standoff_m * p (p = -x_t) [m]
    double ref_speed_mps;       ///< its speed toward the target this cycle (0 unless closing) [m/s]
    double att_limit_rad;       ///< tracking limit on the attitude this cycle [rad]
    double rate_limit_radps;    ///< tracking limit on the rate this cycle [rad/s]
    bool inside;                ///< attitude and rate inside their limits this cycle
    bool berthed;               ///< contact declared this cycle or before
    bool stop;                  ///< no force and no torque (berthed)
} gnc_berth_output_t;

/// Defaults for HERACLES at `dt_s`: gate 0.08 m before the berthing point, within 0.05 m and 2 mm/s,
/// 1 s of dwell; closing at 5 mm/s, holding beyond criterion - 1 sigma, committed in the last 0.04 m;
/// criteria 1 deg and 0.05 deg/s ([B21]), margin 2.9 sigma; without contact indication 0.05 m,
/// 5 mm/s, 3 s (the guidance's).
gnc_berth_config_t gnc_berth_config_default(double dt_s);

/// True if every field is usable.
bool gnc_berth_config_ok(const gnc_berth_config_t *cfg);

/// APPROACH, the regulation point at the gate, counters cleared.
void gnc_berth_reset(const gnc_berth_config_t *cfg, gnc_berth_state_t *st);

/// The limit on a tracking error: criterion - k sigma (may be <= 0: nothing passes).
double gnc_berth_limit(double criterion, double k, double sigma);

/// One FINAL cycle (see the file comment).
void gnc_berth_update(const gnc_berth_config_t *cfg, gnc_berth_state_t *st, const gnc_berth_input_t *in,
                      gnc_berth_output_t *out);

#endif
