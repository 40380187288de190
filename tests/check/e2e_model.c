// Reference model of the ICD receive rules (see e2e_model.h and docs/icd.md "End-to-end protection").
#include "e2e_model.h"

#include <stddef.h>

#include "gnc_icd.h"

static uint8_t crc_table[256];
static bool crc_ready;

static void crc_init(void)
{
    for (unsigned v = 0U; v < 256U; v++) {
        unsigned c = v;
        for (int k = 0; k < 8; k++) {
            c = ((c & 0x80U) != 0U) ? (((c << 1U) ^ 0x1DU) & 0xFFU) : ((c << 1U) & 0xFFU);
        }
        crc_table[v] = (uint8_t)c;
    }
    crc_ready = true;
}

uint8_t model_crc(uint32_t id, const uint8_t data[8])
{
    if (!crc_ready) {
        crc_init();
    }
    uint8_t bytes[9] = {(uint8_t)(id >> 8U), (uint8_t)id};
    for (unsigned i = 0U; i < 7U; i++) {
        bytes[2U + i] = data[i];
    }
    unsigned c = 0xFFU;
    for (unsigned i = 0U; i < 9U; i++) {
        c = crc_table[(c ^ bytes[i]) & 0xFFU];
    }
    return (uint8_t)(c ^ 0xFFU);
}

void model_reset(model_rx_t *m, unsigned max_delta)
{
    for (unsigned i = 0U; i < MODEL_IDS; i++) {
        m->ref[i] = -1;
    }
    m->max_delta = max_delta;
}

// The ICD's frame list, by the generated codec's names (from the DBC).
static bool in_icd(uint32_t id)
{
    switch (id) {
    case GNC_ICD_GND_TICK_FRAME_ID:
    case GNC_ICD_SNS_POS_XY_FRAME_ID:
    case GNC_ICD_SNS_POS_Z_FRAME_ID:
    case GNC_ICD_SNS_VEL_FRAME_ID:
    case GNC_ICD_SNS_ATT_FRAME_ID:
    case GNC_ICD_SNS_RATE_FRAME_ID:
    case GNC_ICD_SNS_TGT_ATT_FRAME_ID:
    case GNC_ICD_GND_CMD_FRAME_ID:
    case GNC_ICD_GND_EPH_W_FRAME_ID:
    case GNC_ICD_GND_EPH_WDOT_FRAME_ID:
    case GNC_ICD_GND_EPH_R_FRAME_ID:
    case GNC_ICD_GND_EPH_E_FRAME_ID:
    case GNC_ICD_SNS_DOCK_FRAME_ID:
    case GNC_ICD_SNS_DCAM_POS_FRAME_ID:
    case GNC_ICD_SNS_DCAM_ATT_FRAME_ID:
        return true;
    default:
        return false;
    }
}

// An attitude frame whose vector part cannot belong to a unit quaternion (the docking camera's
// only when its `valid` says it is a measurement).
static bool impossible_attitude(uint32_t id, const uint8_t data[8])
{
    if (id == GNC_ICD_SNS_DCAM_ATT_FRAME_ID) {
        struct gnc_icd_sns_dcam_att_t c;
        (void)gnc_icd_sns_dcam_att_unpack(&c, data, 8U);
        const double cx = gnc_icd_sns_dcam_att_q_x_decode(c.q_x);
        const double cy = gnc_icd_sns_dcam_att_q_y_decode(c.q_y);
        const double cz = gnc_icd_sns_dcam_att_q_z_decode(c.q_z);
        return (c.valid != 0U) && (((cx * cx) + (cy * cy) + (cz * cz)) > 1.001);
    }
    if ((id != GNC_ICD_SNS_ATT_FRAME_ID) && (id != GNC_ICD_SNS_TGT_ATT_FRAME_ID)) {
        return false;
    }
    struct gnc_icd_sns_att_t a;  // SNS_ATT and SNS_TGT_ATT share one layout
    (void)gnc_icd_sns_att_unpack(&a, data, 8U);
    const double x = gnc_icd_sns_att_q_x_decode(a.q_x);
    const double y = gnc_icd_sns_att_q_y_decode(a.q_y);
    const double z = gnc_icd_sns_att_q_z_decode(a.q_z);
    return ((x * x) + (y * y) + (z * z)) > 1.001;
}

model_verdict_t model_frame(model_rx_t *m, uint32_t id, uint8_t dlc, const uint8_t data[8], unsigned *lost)
{
    *lost = 0U;
    if ((id < 0x100U) || (id > 0x1FFU)) {
        return MODEL_IGNORED;
    }
    if (!in_icd(id)) {
        return MODEL_UNKNOWN_ID;
    }
    if (dlc != 8U) {
        return MODEL_DLC;
    }
    if (model_crc(id, data) != data[7]) {
        return MODEL_CRC;
    }
    const int counter = data[6] >> 4;
    int *ref = &m->ref[id - 0x100U];
    if (*ref >= 0) {
        const int delta = (counter - *ref + 16) % 16;
        if (delta == 0) {
            return MODEL_REPEATED;
        }
        *ref = counter;
        if (delta > (int)m->max_delta) {
            return MODEL_WRONG_SEQUENCE;
        }
        *lost = (unsigned)(delta - 1);
    }
    *ref = counter;
    return impossible_attitude(id, data) ? MODEL_BAD_VALUE : MODEL_ACCEPTED;
}

const char *model_verdict_name(model_verdict_t v)
{
    static const char *const names[MODEL_VERDICTS] = {"ignored", "unknown_id", "dlc", "crc", "repeated",
                                                      "wrong_sequence", "bad_value", "accepted"};
    return ((unsigned)v < (unsigned)MODEL_VERDICTS) ? names[v] : "?";
}
