/* adapt.c -- decoding of the CONFIG extension blocks (the adaptive loop), see adapt.h. */
#include "adapt.h"
#include "proto.h"

static uint16_t decode_adaptive(ijc_adapt_cfg_t *a, const uint8_t *b, uint16_t len)
{
    const uint8_t *f = b + 20;
    if (len != FW_ADAPT_BLOCK_BYTES) return 0x204u;
    if (b[0] != FW_ADAPT_BLOCK_VERSION) return 0x205u;
    if (b[7] > 1u || b[8] > 1u) return 0x206u;
    if (b[10] != 0u || b[11] != 0u) return 0x207u;
    ijc_adapt_cfg_default(a);
    a->model = (ijc_ad_model_t)b[1];
    a->n_joints = b[2];
    a->joint = b[3];
    a->rls.form = (ijc_rls_form_t)b[4];
    a->rls.bound = (ijc_rls_bound_t)b[5];
    a->rls.fact = (ijc_rls_fact_t)b[9];
    a->init = (ijc_ad_init_t)b[6];
    a->joint_side = b[7] != 0u;
    a->learn_closed = b[8] != 0u;
    a->learn_hold = rd_u32(b + 12);
    a->learn_seed = rd_u32(b + 16);
    a->c_R1 = rd_f32(f + 0);
    a->rls.lambda = rd_f32(f + 4);
    a->rls.sigma = rd_f32(f + 8);
    a->rls.trace_max = rd_f32(f + 12);
    a->rls.reset_sigma = rd_f32(f + 16);
    a->rls.dead_zone = rd_f32(f + 20);
    a->b0_min = rd_f32(f + 24);
    a->b0_max = rd_f32(f + 28);
    a->J = rd_f32(f + 32);
    a->B_v = rd_f32(f + 36);
    a->K_t = rd_f32(f + 40);
    a->K_B = rd_f32(f + 44);
    a->R_m = rd_f32(f + 48);
    a->n_gear = rd_f32(f + 52);
    a->learn_amp = rd_f32(f + 56);
    a->learn_time = rd_f32(f + 60);
    return 0u;
}

uint16_t fw_ext_decode(ijc_servo_cfg_t *c, uint8_t id, const uint8_t *blk, uint16_t len)
{
    if (len > FW_EXT_MAX) return 0x203u;
    if (id >= FW_N_EXT) return 0x201u;
    if (id == FW_EXT_NONE) {
        if (len != 0u) return 0x202u;
        return c->scheme == IJC_SCHEME_ADAPTIVE ? 0x208u : 0u;
    }
    return decode_adaptive(&c->adaptive, blk, len);
}
