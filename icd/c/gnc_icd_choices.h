/* Number of choices of each ICD value table (VAL_ lines of the DBC).
 * GENERATED FILE - do not edit. Regenerate with: ground-sim tables generate
 * The values themselves are the cantools codec's _CHOICE macros (gnc_icd.h);
 * flight_sw/src/io/icd_checks.c checks the flight enums against both.
 * Generator: ground_sim.tables 1.0.0; data sha256: 5613736cacadfe02c7162374dce9e83105c590f89a5a9ce888124000a0e082a1
 */
#ifndef GNC_ICD_CHOICES_H
#define GNC_ICD_CHOICES_H

#define GNC_ICD_CHOICES_PROVENANCE \
    "generator=ground_sim.tables 1.0.0; inputs={\"dbc\":\"icd/gnc_icd.dbc\",\"value_tables_sha256\":\"7a355606a87c2081ac0f76a87e957f177fa5a50448bce523ab5f2e9f6d3f6907\"}; sha256=5613736cacadfe02c7162374dce9e83105c590f89a5a9ce888124000a0e082a1"

/* data: everything below this line is covered by sha256 in the provenance string */
/* SNS_POS_Z.suite: 0 NONE, 1 ISL, 2 NAC, 3 WAC */
#define GNC_ICD_SNS_POS_Z_SUITE_CHOICE_COUNT 4u
/* GND_CMD.command: 0 NONE, 1 GO, 2 HOLD, 3 ABORT */
#define GNC_ICD_GND_CMD_COMMAND_CHOICE_COUNT 4u
/* GNC_STATUS.mode: 0 INIT, 1 HOLD, 2 TRANSFER, 3 GLIDESLOPE, 4 FINAL, 5 SAFE, 6 BERTHED, 7 ATTITUDE */
#define GNC_ICD_GNC_STATUS_MODE_CHOICE_COUNT 8u
/* GNC_STATUS.solver: 0 NOT_RUN, 1 CONVERGED, 2 NOT_CONVERGED, 3 NO_STABILISING_START, 4 SINGULAR, 5 INVALID_INPUT */
#define GNC_ICD_GNC_STATUS_SOLVER_CHOICE_COUNT 6u
/* GNC_STATUS.reason: 0 NONE, 1 CONE, 2 SENSOR_LOSS, 3 SOLVER, 4 GROUND_ABORT, 5 BAD_INPUT */
#define GNC_ICD_GNC_STATUS_REASON_CHOICE_COUNT 6u
/* GNC_STATUS.att_ref: 0 POINTING, 1 PROFILE, 2 RELATIVE */
#define GNC_ICD_GNC_STATUS_ATT_REF_CHOICE_COUNT 3u
/* GNC_STATUS.tgt_att: 0 INVALID, 1 UPDATED, 2 PREDICT, 3 REJECTED */
#define GNC_ICD_GNC_STATUS_TGT_ATT_CHOICE_COUNT 4u
/* GNC_TLM_NAV_Z.nav_status: 0 UNINIT, 1 UPDATED, 2 PREDICT, 3 STALE */
#define GNC_ICD_GNC_TLM_NAV_Z_NAV_STATUS_CHOICE_COUNT 4u
/* GNC_VALVE.fdir_kind: 0 NONE, 1 STUCK_ON, 2 STUCK_OFF */
#define GNC_ICD_GNC_VALVE_FDIR_KIND_CHOICE_COUNT 3u
/* GNC_VALVE.safe_action: 0 STOP, 1 RETREAT, 2 CAM */
#define GNC_ICD_GNC_VALVE_SAFE_ACTION_CHOICE_COUNT 3u

#endif /* GNC_ICD_CHOICES_H */
