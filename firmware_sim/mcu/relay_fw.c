/* relay_fw.c -- RELAY_CONFIG / RELAY_STEP: the relay autotune blocks on the target (relay_fw.h). */
#include <stddef.h>
#include "ijc_rt.h"
#include "proto.h"
#include "relay_fw.h"
#include "fw.h"

static ijc_relay_t relay[FW_RELAY_MAX];
static uint8_t     n_relay;           /* blocks configured by the last valid RELAY_CONFIG (0: none) */

static uint8_t on_relay_config(const uint8_t *p, uint16_t len, uint8_t *q, uint16_t *qlen, uint16_t *detail)
{
    ijc_relay_cfg_t c;
    ijc_err_t e;
    real_t T;
    uint8_t j, n;
    if (len != FW_RELAY_CFG_BYTES) { *detail = len; return PERR_PAYLOAD; }
    n = p[0];
    if (p[3] != 0u) { *detail = 0x401u; return PERR_FIELD; }
    if (n == 0u || n > FW_RELAY_MAX) { *detail = 0x402u; return PERR_FIELD; }
    ijc_relay_cfg_default(&c);
    c.n_cycles = p[1];
    c.skip_cycles = p[2];
    c.d = rd_f32(p + 4);
    c.bias = rd_f32(p + 8);
    c.u_max = rd_f32(p + 12);
    c.hyst = rd_f32(p + 16);
    c.e_max = rd_f32(p + 20);
    c.tol = rd_f32(p + 24);
    c.max_steps = rd_u32(p + 28);
    T = rd_f32(p + 32);
    e = ijc_relay_validate(&c, T);          /* on the target, before anything changes */
    if (e == IJC_OK) {
        for (j = 0; j < n; ++j) (void)ijc_relay_init(&relay[j], &c, T);   /* cannot fail after validate */
        n_relay = n;
    }
    q[0] = n;
    q[1] = 0u;
    wr_u16(q + 2, (uint16_t)e);
    *qlen = 4u;
    return 0u;
}

static uint8_t on_relay_step(const uint8_t *p, uint16_t len, uint8_t *q, uint16_t *qlen, uint16_t *detail)
{
    uint8_t j, n, op;
    if (n_relay == 0u) { *detail = 0u; return PERR_STATE; }
    if (len < 4u) { *detail = len; return PERR_PAYLOAD; }
    n = p[0];
    op = p[1];
    if (n != n_relay || len != 4u + FW_RELAY_IN_BYTES * n || p[2] != 0u || p[3] != 0u) {
        *detail = len;
        return PERR_PAYLOAD;
    }
    if (op > FW_RELAY_OP_RESET) { *detail = 0x403u; return PERR_FIELD; }
    if (op == FW_RELAY_OP_RESET)
        for (j = 0; j < n; ++j)
            if (rd_u32(p + 4u + FW_RELAY_IN_BYTES * j) != 0u) { *detail = 0x404u; return PERR_FIELD; }
    for (j = 0; j < n; ++j) {           /* all checks passed: only now does anything change */
        uint8_t *r = q + 4u + FW_RELAY_OUT_BYTES * j;
        ijc_relay_out_t o;
        uint32_t f;
        if (op == FW_RELAY_OP_RESET) {
            ijc_relay_reset(&relay[j]);
            o = relay[j].out;
            f = 0u;
        } else {
            real_t e = rd_f32(p + 4u + FW_RELAY_IN_BYTES * j);
            pil_probe_step_begin();
            f = ijc_relay_step(&relay[j], e, &o);
            pil_probe_step_end();
        }
        wr_f32(r + 0, o.u);
        wr_f32(r + 4, o.period);
        wr_f32(r + 8, o.amplitude);
        wr_u32(r + 12, o.cycles);
        wr_u32(r + 16, f);
    }
    q[0] = n; q[1] = op; q[2] = 0u; q[3] = 0u;
    *qlen = (uint16_t)(4u + FW_RELAY_OUT_BYTES * n);
    return 0u;
}

uint8_t fw_relay_request(uint8_t type, const uint8_t *rq, uint16_t len, uint8_t *reply,
                         uint16_t *reply_len, uint16_t *detail)
{
    *reply_len = 0u;
    *detail = 0u;
    if (type == MSG_RELAY_CONFIG) return on_relay_config(rq, len, reply, reply_len, detail);
    if (type == MSG_RELAY_STEP) return on_relay_step(rq, len, reply, reply_len, detail);
    return PERR_TYPE;
}
