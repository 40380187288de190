// Unit tests: the mode manager (gnc/modes.h), every transition and every fault cause.
#include <math.h>
#include <string.h>

#include "check.h"
#include "gnc/modes.h"

void suite_modes(void);

static gnc_modes_config_t cfg;
static gnc_modes_state_t st;
static gnc_modes_input_t in;
static gnc_modes_output_t out;
static uint8_t seq;

// A healthy cycle at a hold point, nothing commanded.
static void healthy(double t)
{
    (void)memset(&in, 0, sizeof(in));
    in.t_s = t;
    in.nav_usable = true;
    in.have_estimate = true;
    in.att_usable = true;
    in.at_hp_arrived = true;
    in.nav_ready = true;
    in.rho_m[0] = -100.0;
}

static void step(void)
{
    gnc_modes_update(&cfg, &st, &in, &out);
    in.t_s += 0.5;
}

static void command(uint8_t c)
{
    in.command = c;
    in.command_seq = ++seq;
    in.command_fresh = true;
    step();
    in.command_fresh = false;
    in.command = (uint8_t)GNC_CMD_NONE;
}

// Fresh manager, in HOLD at hold point `hp`.
static void start_hold(uint32_t hp)
{
    cfg = gnc_modes_config_default();
    cfg.auto_sequence = false;
    cfg.sensor_loss_s = 10.0;
    gnc_modes_reset(&st);
    healthy(0.0);
    in.hp_index = hp;
    in.nav_usable = false;
    step();
    CHECK(out.mode == GNC_MODE_INIT);
    in.nav_usable = true;
    step();
    CHECK(out.mode == GNC_MODE_HOLD && out.entered && out.hold_kind == GNC_HOLD_AT_HP);
}

// An open-loop transfer must not start on an unconverged estimate: GO is rejected (counted as bad
// input) until the guidance says the navigation is ready, and then accepted.
static void test_go_waits_for_navigation(void)
{
    start_hold(0U);
    in.nav_ready = false;
    command((uint8_t)GNC_CMD_GO);
    CHECK(out.mode == GNC_MODE_HOLD && out.command_rejected);
    in.nav_ready = true;
    command((uint8_t)GNC_CMD_GO);
    CHECK(out.mode == GNC_MODE_TRANSFER && out.entered && !out.command_rejected);
}

static void test_nominal_sequence(void)
{
    start_hold(0U);
    command((uint8_t)GNC_CMD_GO);
    CHECK(out.mode == GNC_MODE_TRANSFER && out.entered && !out.command_rejected);
    step();
    CHECK(out.mode == GNC_MODE_TRANSFER && !out.entered);
    in.leg_complete = true;
    step();
    in.leg_complete = false;
    CHECK(out.mode == GNC_MODE_HOLD && out.hold_kind == GNC_HOLD_AT_HP);
    in.hp_index = 3U;
    command((uint8_t)GNC_CMD_GO);
    CHECK(out.mode == GNC_MODE_GLIDESLOPE);
    in.plan_complete = true;
    step();
    in.plan_complete = false;
    CHECK(out.mode == GNC_MODE_FINAL);
    in.berthed = true;
    step();
    CHECK(out.mode == GNC_MODE_BERTHED && out.reason == GNC_REASON_NONE);
    command((uint8_t)GNC_CMD_GO);
    CHECK(out.mode == GNC_MODE_BERTHED && out.command_rejected);
    CHECK(gnc_modes_counters(&st).transitions == 6U);
}

static void test_go_rules(void)
{
    start_hold(1U);
    in.at_hp_arrived = false;
    command((uint8_t)GNC_CMD_GO);  // not arrived: rejected
    CHECK(out.mode == GNC_MODE_HOLD && out.command_rejected);
    in.at_hp_arrived = true;
    in.command = (uint8_t)GNC_CMD_GO;
    in.command_seq = seq;  // the same sequence number again: ignored
    in.command_fresh = true;
    step();
    in.command_fresh = false;
    CHECK(out.mode == GNC_MODE_HOLD && !out.command_rejected && gnc_modes_counters(&st).commands_repeated == 1U);
    command(9U);  // unknown code
    CHECK(out.command_rejected && out.mode == GNC_MODE_HOLD);
    command((uint8_t)GNC_CMD_GO);
    CHECK(out.mode == GNC_MODE_TRANSFER);
    command((uint8_t)GNC_CMD_GO);  // GO while moving: rejected
    CHECK(out.command_rejected && out.mode == GNC_MODE_TRANSFER);
    command((uint8_t)GNC_CMD_HOLD);  // HOLD in a leg: hold in place
    CHECK(out.mode == GNC_MODE_HOLD && out.hold_kind == GNC_HOLD_IN_PLACE);
    in.off_hp_hold = true;
    in.at_hp_arrived = false;
    command((uint8_t)GNC_CMD_GO);  // resume toward the next hold point
    CHECK(out.mode == GNC_MODE_HOLD && out.hold_kind == GNC_HOLD_RESUME && !out.command_rejected);
    const gnc_modes_counters_t c = gnc_modes_counters(&st);
    CHECK(c.commands_rejected == 3U && c.commands_accepted == 3U);
}

static void test_auto_sequence(void)
{
    start_hold(2U);
    cfg.auto_sequence = true;
    step();
    CHECK(out.mode == GNC_MODE_HOLD);
    command((uint8_t)GNC_CMD_HOLD);  // a ground HOLD inhibits the automatic departure
    in.departure_due = true;
    step();
    CHECK(out.mode == GNC_MODE_HOLD);
    command((uint8_t)GNC_CMD_GO);
    CHECK(out.mode == GNC_MODE_TRANSFER);
    in.departure_due = false;
    in.leg_complete = true;
    step();
    in.leg_complete = false;
    CHECK(out.mode == GNC_MODE_HOLD);
    in.departure_due = true;  // no HOLD pending now: departs by itself
    in.hp_index = 3U;
    step();
    CHECK(out.mode == GNC_MODE_GLIDESLOPE);
}

static void test_ground_abort_and_safe_action(void)
{
    start_hold(3U);
    in.rho_m[0] = -100.0;
    command((uint8_t)GNC_CMD_ABORT);
    CHECK(out.mode == GNC_MODE_SAFE && out.reason == GNC_REASON_GROUND_ABORT && out.safe_action == GNC_SAFE_CAM);
    command((uint8_t)GNC_CMD_ABORT);  // already safe: nothing, not an error
    CHECK(out.mode == GNC_MODE_SAFE && !out.command_rejected);
    command((uint8_t)GNC_CMD_GO);  // GO in SAFE: rejected
    CHECK(out.mode == GNC_MODE_SAFE && out.command_rejected);
    in.nav_usable = false;
    command((uint8_t)GNC_CMD_HOLD);  // recovery needs an estimate
    CHECK(out.mode == GNC_MODE_SAFE && out.command_rejected);
    in.nav_usable = true;
    command((uint8_t)GNC_CMD_HOLD);
    CHECK(out.mode == GNC_MODE_HOLD && out.hold_kind == GNC_HOLD_IN_PLACE && out.reason == GNC_REASON_GROUND_ABORT);
    CHECK(gnc_modes_counters(&st).cam_entries == 1U);
    // The SAFE action rule of the earlier -V-bar retreat (no longer chosen by the manager).
    const double far[3] = {-5000.0, 0.0, 0.0};
    const double close[3] = {-5.5, 0.0, 0.0};
    const double ahead[3] = {30.0, 0.0, 0.0};
    const double ok[3] = {-30.0, 5.0, 2.0};
    CHECK(gnc_modes_safe_action(&cfg, true, far) == GNC_SAFE_STOP);
    CHECK(gnc_modes_safe_action(&cfg, true, close) == GNC_SAFE_STOP);
    CHECK(gnc_modes_safe_action(&cfg, true, ahead) == GNC_SAFE_STOP);
    CHECK(gnc_modes_safe_action(&cfg, true, ok) == GNC_SAFE_RETREAT);
    CHECK(gnc_modes_safe_action(&cfg, false, ok) == GNC_SAFE_STOP);
}

static void test_sensor_loss(void)
{
    start_hold(1U);
    in.nav_usable = false;
    for (unsigned k = 0U; k < 20U; k++) {  // 10 s: not yet
        step();
    }
    CHECK(out.mode == GNC_MODE_HOLD);
    step();
    step();
    // the estimate still exists (propagated): the CAM, not a coast
    CHECK(out.mode == GNC_MODE_SAFE && out.reason == GNC_REASON_SENSOR_LOSS && out.safe_action == GNC_SAFE_CAM);
    // a stale attitude or rate: SAFE in the same cycle, and STOP even where a retreat would apply
    start_hold(1U);
    in.att_usable = false;
    step();
    CHECK(out.mode == GNC_MODE_SAFE && out.entered && out.reason == GNC_REASON_SENSOR_LOSS &&
          out.safe_action == GNC_SAFE_STOP);
    CHECK(gnc_modes_safe_action(&cfg, true, in.rho_m) == GNC_SAFE_RETREAT);
    // an intermittent loss restarts the clock
    start_hold(1U);
    for (unsigned k = 0U; k < 60U; k++) {
        in.nav_usable = (k % 15U) == 14U;
        step();
    }
    CHECK(out.mode == GNC_MODE_HOLD);
}

// SAFE action: STOP without an attitude or without any estimate; a SAFE that began with STOP takes
// the CAM as soon as both are there (once), and recovers by a ground HOLD then GO.
static void test_safe_stop_then_cam(void)
{
    start_hold(3U);
    in.att_usable = false;
    step();
    CHECK(out.mode == GNC_MODE_SAFE && out.safe_action == GNC_SAFE_STOP && !out.action_changed);
    step();
    CHECK(out.safe_action == GNC_SAFE_STOP && !out.action_changed);
    in.att_usable = true;
    step();
    CHECK(out.mode == GNC_MODE_SAFE && out.safe_action == GNC_SAFE_CAM && out.action_changed && !out.entered);
    step();
    CHECK(out.safe_action == GNC_SAFE_CAM && !out.action_changed);
    CHECK(gnc_modes_counters(&st).cam_entries == 1U && gnc_modes_counters(&st).safe_stops == 1U);
    command((uint8_t)GNC_CMD_GO);  // GO in SAFE: rejected, the ground must HOLD first
    CHECK(out.mode == GNC_MODE_SAFE && out.command_rejected);
    command((uint8_t)GNC_CMD_HOLD);
    CHECK(out.mode == GNC_MODE_HOLD && out.hold_kind == GNC_HOLD_IN_PLACE);
    in.at_hp_arrived = false;
    in.off_hp_hold = true;
    command((uint8_t)GNC_CMD_GO);  // holding off a hold point: GO resumes toward the next one
    CHECK(out.mode == GNC_MODE_HOLD && out.hold_kind == GNC_HOLD_RESUME && !out.command_rejected);
    // No estimate at all (never navigated): STOP, and it stays STOP while there is none.
    start_hold(3U);
    in.nav_usable = false;
    in.have_estimate = false;
    command((uint8_t)GNC_CMD_ABORT);
    CHECK(out.mode == GNC_MODE_SAFE && out.safe_action == GNC_SAFE_STOP);
    step();
    CHECK(out.safe_action == GNC_SAFE_STOP);
}

static void test_bad_input(void)
{
    start_hold(2U);
    in.bad_input = true;
    for (unsigned k = 0U; k < 5U; k++) {
        step();
    }
    CHECK(out.mode == GNC_MODE_HOLD);
    in.bad_input = false;
    step();  // one good cycle resets the streak
    in.bad_input = true;
    for (unsigned k = 0U; k < 5U; k++) {
        step();
    }
    CHECK(out.mode == GNC_MODE_HOLD);
    step();
    CHECK(out.mode == GNC_MODE_SAFE && out.reason == GNC_REASON_BAD_INPUT);
    // contradictory commands, persistently, are bad input too
    start_hold(0U);
    command((uint8_t)GNC_CMD_GO);
    for (unsigned k = 0U; k < 6U; k++) {
        command((uint8_t)GNC_CMD_GO);
    }
    CHECK(out.mode == GNC_MODE_SAFE && out.reason == GNC_REASON_BAD_INPUT);
    CHECK(gnc_modes_counters(&st).safe_entries[GNC_REASON_BAD_INPUT] == 1U);
}

static void test_solver_fault(void)
{
    start_hold(3U);
    in.sdre_fault = true;  // outside FINAL the SDRE is not in use: no effect
    step();
    CHECK(out.mode == GNC_MODE_HOLD);
    in.sdre_fault = false;
    command((uint8_t)GNC_CMD_GO);
    in.plan_complete = true;
    step();
    in.plan_complete = false;
    CHECK(out.mode == GNC_MODE_FINAL);
    in.sdre_fault = true;
    in.rho_m[0] = -8.0;
    step();
    CHECK(out.mode == GNC_MODE_SAFE && out.reason == GNC_REASON_SOLVER && out.safe_action == GNC_SAFE_CAM);
}

static void test_cone_violation(void)
{
    start_hold(3U);
    in.cone_violated = true;  // not checked in HOLD
    for (unsigned k = 0U; k < 8U; k++) {
        step();
    }
    CHECK(out.mode == GNC_MODE_HOLD);
    in.cone_violated = false;
    command((uint8_t)GNC_CMD_GO);
    CHECK(out.mode == GNC_MODE_GLIDESLOPE);
    in.cone_violated = true;
    in.rho_m[0] = -4.0;  // inside the keep-out (in the corridor): the CAM leaves it along the approach axis
    for (unsigned k = 0U; k < 3U; k++) {
        step();
    }
    CHECK(out.mode == GNC_MODE_GLIDESLOPE);
    step();
    CHECK(out.mode == GNC_MODE_SAFE && out.reason == GNC_REASON_CONE && out.safe_action == GNC_SAFE_CAM);
    // ground abort from FINAL, and from INIT
    start_hold(3U);
    command((uint8_t)GNC_CMD_GO);
    in.plan_complete = true;
    step();
    CHECK(out.mode == GNC_MODE_FINAL);
    command((uint8_t)GNC_CMD_ABORT);
    CHECK(out.mode == GNC_MODE_SAFE && out.reason == GNC_REASON_GROUND_ABORT);
    gnc_modes_reset(&st);
    healthy(0.0);
    in.nav_usable = false;
    in.have_estimate = false;
    command((uint8_t)GNC_CMD_ABORT);
    CHECK(out.mode == GNC_MODE_SAFE && out.safe_action == GNC_SAFE_STOP);
}

void suite_modes(void)
{
    RUN_TEST(test_nominal_sequence);
    RUN_TEST(test_go_waits_for_navigation);
    RUN_TEST(test_go_rules);
    RUN_TEST(test_auto_sequence);
    RUN_TEST(test_ground_abort_and_safe_action);
    RUN_TEST(test_sensor_loss);
    RUN_TEST(test_safe_stop_then_cam);
    RUN_TEST(test_bad_input);
    RUN_TEST(test_solver_fault);
    RUN_TEST(test_cone_violation);
}
