/* adapt.c -- the adaptive-model hook; only model 0 (none) exists so far. */
#include "adapt.h"

uint16_t fw_model_config(fw_model_t *m, ijc_servo_cfg_t *c, uint8_t id, const uint8_t *params,
                         uint16_t len)
{
    (void)params;
    (void)c;
    if (len > FW_MODEL_PARAM_MAX) return 3u;
    if (id >= FW_N_MODELS) return 1u;      /* unknown model */
    if (id == FW_MODEL_NONE && len != 0u) return 2u;   /* "none" takes no parameters */
    m->id = id;
    return 0u;
}

void fw_model_reset(fw_model_t *m, real_t pos0) { (void)m; (void)pos0; }

void fw_model_pre_step(fw_model_t *m, ijc_servo_in_t *in) { (void)m; (void)in; }

void fw_model_post_step(fw_model_t *m, const ijc_servo_in_t *in, const ijc_servo_out_t *out,
                        uint32_t status)
{
    (void)m; (void)in; (void)out; (void)status;
}
