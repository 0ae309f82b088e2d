/*
 * main.c -- reference firmware main loop (the shape of a real port).
 *
 *   boot -> HELLO(nonce) -> CONFIG x n (+ adaptive block; validated on target before
 *           anything changes: a rejected config leaves the running servo as it was)
 *        -> RESET -> { STEP } ... -> EXIT
 *   (VSA_CONFIG, then VSA_STEP, at any time after HELLO: the VSA command blocks, vsa_fw.c)
 *
 * Every request is framed, length-, CRC- and sequence-checked before any
 * effect; a malformed, out-of-sequence or out-of-state frame is answered by an
 * ERROR frame and changes nothing (servo state untouched, expected sequence
 * number unchanged).  In a port the STEP body (quantised sensors in, one
 * ijc_servo_step per joint, commands out) is what the control-timer interrupt
 * does; here it is driven by the host in lockstep.
 */
#include <stddef.h>
#include <stdint.h>
#include "ijc_rt.h"
#include "fw.h"
#include "proto.h"
#include "adapt.h"
#include "vsa_fw.h"
#include "relay_fw.h"
#ifdef IJC_JOINT_CONFIG_H              /* -DIJC_JOINT_CONFIG_H='"joint_config.h"' (ijc-rt export-c) */
#include IJC_JOINT_CONFIG_H
typedef char fw_check_joint_config_n[(IJC_JOINT_CONFIG_N <= FW_MAX_JOINTS) ? 1 : -1];
#endif

/* STEP record sizes follow the header: IJC_SERVO_IN_N / IJC_SERVO_OUT_N real_t
 * each (ijc_rt.h guarantees the in/out structs are plain real_t arrays), each
 * element sent as an explicit little-endian binary32, in member order. */
#define IN_BYTES  (4u * IJC_SERVO_IN_N)
#define OUT_BYTES (4u * IJC_SERVO_OUT_N + 4u)
#define REC_MAX   (IN_BYTES > OUT_BYTES ? IN_BYTES : OUT_BYTES)
#define RAW_MAX   (PROTO_HDR + 4u + FW_MAX_JOINTS * REC_MAX + PROTO_CRC)
#define ENC_MAX   (RAW_MAX + RAW_MAX / 254u + 2u)
typedef char fw_check_cfg_fits[(RAW_MAX >= PROTO_HDR + 4u + CFG_WIRE_BYTES + FW_EXT_MAX + PROTO_CRC) ? 1 : -1];
typedef char fw_check_relay_fits[(RAW_MAX >= PROTO_HDR + FW_RELAY_REPLY_MAX + PROTO_CRC &&
                                  RAW_MAX >= PROTO_HDR + FW_RELAY_REQ_MAX + PROTO_CRC) ? 1 : -1];
typedef char fw_check_vsa_fits[(RAW_MAX >= PROTO_HDR + FW_VSA_REPLY_MAX + PROTO_CRC &&
                                RAW_MAX >= PROTO_HDR + FW_VSA_REQ_MAX + PROTO_CRC) ? 1 : -1];
typedef char fw_check_real[(sizeof(real_t) == 4u) ? 1 : -1];

static ijc_servo_t     servo[FW_MAX_JOINTS];
/* RLS storage of the adaptive loop, attached (ijc_servo_attach_adaptive) to
 * adaptive servos only; a fixed-gain servo gets NULL.  This firmware accepts
 * any mix of schemes, so it holds one block per joint slot; a port allocates
 * exactly one ijc_adapt_t per adaptive joint. */
static ijc_adapt_t     adapt_block[FW_MAX_JOINTS];
static ijc_servo_in_t  in_buf[FW_MAX_JOINTS];
static ijc_servo_out_t out_buf[FW_MAX_JOINTS];
static uint32_t        st_buf[FW_MAX_JOINTS];
static uint8_t         n_joints;          /* bank size set by CONFIG index 0 */
static uint32_t        cfg_ok_mask;       /* bit j: joint j configured and valid */

static uint8_t  rx_enc[ENC_MAX];
static uint8_t  rx_raw[RAW_MAX];
static uint8_t  tx_raw[RAW_MAX];
static uint8_t  tx_enc[ENC_MAX + 1u];
static uint16_t expect_seq;               /* never reset within a boot (replay protection) */
static uint32_t hello_nonce;              /* host nonce of the last accepted HELLO (0: none yet) */
static uint16_t epoch;                    /* HELLOs accepted since boot */
static uint32_t n_ok, n_err, n_steps;

static void send(uint8_t type, uint16_t seq, size_t len)   /* payload already in tx_raw+6 */
{
    size_t n;
    tx_raw[0] = type;
    tx_raw[1] = (uint8_t)PROTO_VERSION;
    wr_u16(tx_raw + 2, seq);
    wr_u16(tx_raw + 4, (uint16_t)len);
    wr_u32(tx_raw + PROTO_HDR + len, proto_crc32(tx_raw, PROTO_HDR + len));
    n = proto_cobs_encode(tx_raw, PROTO_HDR + len + PROTO_CRC, tx_enc);
    tx_enc[n++] = 0u;
    tr_write(tx_enc, (uint32_t)n);
}

static void send_error(uint8_t code, uint8_t rx_type, uint16_t rx_seq, uint16_t detail)
{
    uint8_t *p = tx_raw + PROTO_HDR;
    p[0] = code;
    p[1] = rx_type;
    wr_u16(p + 2, expect_seq);
    wr_u16(p + 4, rx_seq);
    wr_u16(p + 6, detail);
    ++n_err;
    send(MSG_ERROR, expect_seq, 8u);
}

/* ---- configuration: explicit field-by-field decoding (no struct images) ---- */
static uint16_t decode_cfg(const uint8_t *b, ijc_servo_cfg_t *c)
{
    const uint8_t *f = b + 12;
    int i;
    for (i = 8; i <= 10; ++i)
        if (b[i] > 1u) return (uint16_t)(0x100u | (unsigned)i);   /* bool not 0/1 */
    if (b[11] != 0u) return 0x10Bu;
    ijc_servo_cfg_default(c);
    c->scheme = (ijc_scheme_t)b[0];
    c->disc = (ijc_disc_t)b[1];
    c->aw = (ijc_aw_t)b[2];
    c->vel_source = (ijc_vel_source_t)b[3];
    c->ff_mode = (ijc_ff_mode_t)b[4];
    c->safe_mode = (ijc_safe_mode_t)b[5];
    c->svf.disc = (ijc_svf_disc_t)b[6];
    c->svf.input = (ijc_svf_input_t)b[7];
    c->sat_v.enabled = b[8] != 0u;
    c->sat_a.enabled = b[9] != 0u;
    c->sat_u.enabled = b[10] != 0u;
    c->T = rd_f32(f + 0);     c->k_tp = rd_f32(f + 4);   c->k_tv = rd_f32(f + 8);
    c->k_ta = rd_f32(f + 12); c->K_P = rd_f32(f + 16);   c->T_P = rd_f32(f + 20);
    c->K_V = rd_f32(f + 24);  c->T_V = rd_f32(f + 28);   c->K_A = rd_f32(f + 32);
    c->T_A = rd_f32(f + 36);  c->Tt = rd_f32(f + 40);
    c->sat_v.lo = rd_f32(f + 44); c->sat_v.hi = rd_f32(f + 48); c->sat_v.rate = rd_f32(f + 52);
    c->sat_a.lo = rd_f32(f + 56); c->sat_a.hi = rd_f32(f + 60); c->sat_a.rate = rd_f32(f + 64);
    c->sat_u.lo = rd_f32(f + 68); c->sat_u.hi = rd_f32(f + 72); c->sat_u.rate = rd_f32(f + 76);
    c->svf.wn = rd_f32(f + 80); c->svf.zeta = rd_f32(f + 84); c->svf.T = rd_f32(f + 88);
    c->ff_k_m = rd_f32(f + 92); c->ff_T_m = rd_f32(f + 96);
    c->safe_value = rd_f32(f + 100); c->input_max = rd_f32(f + 104);
    return 0u;
}

/* (Re)open a session.  Like every request HELLO carries the expected sequence
 * number (0 after boot; a host that does not know it learns it from the ERROR
 * frame), plus a u32 nonce chosen by the host: non-zero and different from the
 * last accepted one.  The sequence counter is never reset within a boot, so
 * neither a replayed HELLO nor any replayed older request (e.g. the boot
 * CONFIG) is accepted again. */
static void on_hello(uint16_t seq, const uint8_t *rq, uint16_t len)
{
    uint8_t *p = tx_raw + PROTO_HDR;
    uint32_t nonce;
    if (len != 4u) { send_error(PERR_PAYLOAD, MSG_HELLO, seq, len); return; }
    nonce = rd_u32(rq);
    if (nonce == 0u || nonce == hello_nonce) { send_error(PERR_REPLAY, MSG_HELLO, seq, 0u); return; }
    hello_nonce = nonce;
    ++epoch;
    ++expect_seq;
    p[0] = (uint8_t)PROTO_VERSION;
    p[1] = (uint8_t)sizeof(real_t);
    p[2] = (uint8_t)FW_MAX_JOINTS;
    p[3] = tr_id;
    wr_u16(p + 4, (uint16_t)sizeof(ijc_servo_t));
    wr_u16(p + 6, (uint16_t)sizeof(ijc_servo_state_t));
    wr_u16(p + 8, (uint16_t)sizeof(ijc_servo_cfg_t));
    p[10] = (uint8_t)IJC_VERSION_MAJOR;
    p[11] = (uint8_t)IJC_VERSION_MINOR;
    p[12] = (uint8_t)FW_N_EXT;
    p[13] = (uint8_t)FW_ADAPT_BLOCK_VERSION;
    wr_u16(p + 14, (uint16_t)CFG_WIRE_BYTES);
    p[16] = (uint8_t)IJC_SERVO_IN_N;
    p[17] = (uint8_t)IJC_SERVO_OUT_N;
    wr_u16(p + 18, (uint16_t)RAW_MAX);
    wr_u16(p + 20, (uint16_t)sizeof(ijc_adapt_t));
    p[22] = (uint8_t)IJC_RLS_MAX;
    p[23] = (uint8_t)IJC_MAX_JOINTS;
    wr_u16(p + 24, (uint16_t)FW_ADAPT_BLOCK_BYTES);
    p[26] = (uint8_t)FW_VSA_MAX;          /* VSA command blocks held (0: no VSA frames) */
    p[27] = (uint8_t)FW_VSA_VERSION;
    wr_u32(p + 28, hello_nonce);          /* echo of the host's nonce */
    wr_u16(p + 32, epoch);
    wr_u16(p + 34, expect_seq);           /* the sequence number the next request must carry */
    send(MSG_HELLO | MSG_REPLY, seq, HELLO_REPLY_BYTES);
}

static void on_config(uint16_t seq, const uint8_t *p, uint16_t len)
{
    ijc_servo_cfg_t c;
    uint8_t n, j;
    uint16_t plen, bad;
    ijc_err_t e;
    if (len < 4u + CFG_WIRE_BYTES) { send_error(PERR_PAYLOAD, MSG_CONFIG, seq, len); return; }
    n = p[0];
    j = p[1];
    plen = rd_u16(p + 4 + 122);
    if (len != 4u + CFG_WIRE_BYTES + plen) { send_error(PERR_PAYLOAD, MSG_CONFIG, seq, len); return; }
    if (n == 0u || n > FW_MAX_JOINTS || j >= n || (j > 0u && n != n_joints)) {
        send_error(PERR_STATE, MSG_CONFIG, seq, (uint16_t)((n << 8) | j));
        return;
    }
    bad = decode_cfg(p + 4, &c);
    if (bad == 0u && p[4 + 121] != 0u) bad = 0x179u;
    if (bad == 0u) bad = fw_ext_decode(&c, p[4 + 120], p + 4 + CFG_WIRE_BYTES, plen);
    if (bad) { send_error(PERR_FIELD, MSG_CONFIG, seq, bad); return; }
    /* transactional: the decoded config (scratch c) is validated first; a
     * rejected config leaves the running servo, the bank size and every
     * configured bit exactly as they were */
    pil_probe_init_begin();
    e = ijc_servo_validate(&c);                   /* validated on the target */
    if (e == IJC_OK) {
        ijc_servo_attach_adaptive(&servo[j], c.scheme == IJC_SCHEME_ADAPTIVE ? &adapt_block[j] : NULL);
        e = ijc_servo_init(&servo[j], &c);        /* cannot fail after validate */
    }
    pil_probe_init_end();
    if (e == IJC_OK) {
        if (j == 0u) { n_joints = n; cfg_ok_mask = 0u; }   /* joint 0 opens a new bank */
        cfg_ok_mask |= 1u << j;
    }
    ++expect_seq;
    {
        uint8_t *q = tx_raw + PROTO_HDR;
        q[0] = j;
        q[1] = 0u;
        wr_u16(q + 2, (uint16_t)e);
        send(MSG_CONFIG | MSG_REPLY, seq, 4u);
    }
}

static int all_configured(void)
{
    return n_joints > 0u && cfg_ok_mask == ((n_joints >= 32u) ? 0xFFFFFFFFu : ((1u << n_joints) - 1u));
}

static void on_reset(uint16_t seq, const uint8_t *p, uint16_t len)
{
    uint8_t j;
    if (!all_configured()) { send_error(PERR_STATE, MSG_RESET, seq, cfg_ok_mask & 0xFFFFu); return; }
    if (len != 4u * n_joints) { send_error(PERR_PAYLOAD, MSG_RESET, seq, len); return; }
    for (j = 0; j < n_joints; ++j) {
        real_t pos0 = rd_f32(p + 4u * j);
        ijc_servo_reset(&servo[j], pos0);
    }
    ++expect_seq;
    send(MSG_RESET | MSG_REPLY, seq, 0u);
}

static void on_step(uint16_t seq, const uint8_t *p, uint16_t len)
{
    uint8_t j, n;
    uint8_t *q;
    if (!all_configured()) { send_error(PERR_STATE, MSG_STEP, seq, cfg_ok_mask & 0xFFFFu); return; }
    n = p[0];
    if (len < 4u || n != n_joints || len != 4u + IN_BYTES * n) {
        send_error(PERR_PAYLOAD, MSG_STEP, seq, len);
        return;
    }
    /* all checks passed: only now does anything change */
    for (j = 0; j < n; ++j) {
        const uint8_t *r = p + 4u + IN_BYTES * j;
        real_t *x = &in_buf[j].pos;            /* members in order: pos, vel, pos_d, ... */
        unsigned k;
        for (k = 0; k < IJC_SERVO_IN_N; ++k) x[k] = rd_f32(r + 4u * k);
    }
    for (j = 0; j < n; ++j) {       /* what the control-timer ISR of a port does */
        pil_probe_step_begin();
        st_buf[j] = ijc_servo_step(&servo[j], &in_buf[j], &out_buf[j]);
        pil_probe_step_end();
    }
    n_steps += n;
    ++expect_seq;
    q = tx_raw + PROTO_HDR;
    q[0] = n; q[1] = 0u; q[2] = 0u; q[3] = 0u;
    for (j = 0; j < n; ++j) {
        uint8_t *r = q + 4u + OUT_BYTES * j;
        const real_t *y = &out_buf[j].u;       /* members in order: u, pos_est, ... */
        unsigned k;
        for (k = 0; k < IJC_SERVO_OUT_N; ++k) wr_f32(r + 4u * k, y[k]);
        wr_u32(r + 4u * IJC_SERVO_OUT_N, st_buf[j]);
    }
    send(MSG_STEP | MSG_REPLY, seq, 4u + OUT_BYTES * n);
}

/* VSA_CONFIG / VSA_STEP: the command blocks of vsa_fw.c (checked there before any effect) */
static void on_vsa(uint8_t type, uint16_t seq, const uint8_t *p, uint16_t len)
{
    uint16_t n = 0u, detail = 0u;
    uint8_t code = fw_vsa_request(type, p, len, tx_raw + PROTO_HDR, &n, &detail);
    if (code != 0u) { send_error(code, type, seq, detail); return; }
    ++expect_seq;
    send((uint8_t)(type | MSG_REPLY), seq, n);
}

/* RELAY_CONFIG / RELAY_STEP: the relay autotune blocks of relay_fw.c (checked there first) */
static void on_relay(uint8_t type, uint16_t seq, const uint8_t *p, uint16_t len)
{
    uint16_t n = 0u, detail = 0u;
    uint8_t code = fw_relay_request(type, p, len, tx_raw + PROTO_HDR, &n, &detail);
    if (code != 0u) { send_error(code, type, seq, detail); return; }
    ++expect_seq;
    send((uint8_t)(type | MSG_REPLY), seq, n);
}

static void on_stats(uint16_t seq)
{
    uint8_t *q = tx_raw + PROTO_HDR;
    wr_u32(q + 0, n_ok);
    wr_u32(q + 4, n_err);
    wr_u32(q + 8, fw_stack_used());
    wr_u32(q + 12, n_steps);
    wr_u32(q + 16, cfg_ok_mask);
    ++expect_seq;
    send(MSG_STATS | MSG_REPLY, seq, 20u);
}

/* one complete frame (the bytes before a 0x00 delimiter); returns 1 on EXIT */
static int handle(const uint8_t *enc, size_t n_enc)
{
    size_t n = proto_cobs_decode(enc, n_enc, rx_raw, sizeof rx_raw);
    uint8_t type;
    uint16_t seq, len;
    if (n == (size_t)-1 || n < PROTO_HDR + PROTO_CRC) {
        send_error(PERR_FRAMING, 0u, 0xFFFFu, (uint16_t)n_enc);
        return 0;
    }
    type = rx_raw[0];
    seq = rd_u16(rx_raw + 2);
    len = rd_u16(rx_raw + 4);
    if (proto_crc32(rx_raw, n - PROTO_CRC) != rd_u32(rx_raw + n - PROTO_CRC)) {
        send_error(PERR_CRC, type, seq, (uint16_t)n);
        return 0;
    }
    if ((size_t)len + PROTO_HDR + PROTO_CRC != n) { send_error(PERR_LENGTH, type, seq, (uint16_t)n); return 0; }
    if (rx_raw[1] != PROTO_VERSION) { send_error(PERR_VERSION, type, seq, rx_raw[1]); return 0; }
    if (seq != expect_seq) { send_error(PERR_SEQ, type, seq, 0u); return 0; }
    {
        uint32_t before = n_err;
        const uint8_t *pl = rx_raw + PROTO_HDR;
        switch (type) {
        case MSG_HELLO: on_hello(seq, pl, len); break;
        case MSG_CONFIG: on_config(seq, pl, len); break;
        case MSG_RESET: on_reset(seq, pl, len); break;
        case MSG_STEP:
            pil_probe_frame_begin();
            on_step(seq, pl, len);
            pil_probe_frame_end();
            break;
        case MSG_STATS: on_stats(seq); break;
        case MSG_VSA_CONFIG: case MSG_VSA_STEP: on_vsa(type, seq, pl, len); break;
        case MSG_RELAY_CONFIG: case MSG_RELAY_STEP: on_relay(type, seq, pl, len); break;
        case MSG_EXIT:
            ++expect_seq;
            send(MSG_EXIT | MSG_REPLY, seq, 0u);
            return 1;
        default: send_error(PERR_TYPE, type, seq, 0u); break;
        }
        if (n_err == before) ++n_ok;
    }
    return 0;
}

/* With a generated header (ijc-rt export-c) the servos are configured at boot
 * from its ijc_joint_config[] (validated on the target like a CONFIG frame);
 * the host may RESET and STEP at once.  A later CONFIG still replaces them. */
static void boot_config(void)
{
#ifdef IJC_JOINT_CONFIG_H
    uint8_t j;
    for (j = 0; j < IJC_JOINT_CONFIG_N; ++j)          /* all or none */
        if (ijc_servo_validate(&ijc_joint_config[j]) != IJC_OK) return;
    for (j = 0; j < IJC_JOINT_CONFIG_N; ++j) {
        const ijc_servo_cfg_t *c = &ijc_joint_config[j];
        ijc_servo_attach_adaptive(&servo[j], c->scheme == IJC_SCHEME_ADAPTIVE ? &adapt_block[j] : NULL);
        (void)ijc_servo_init(&servo[j], c);           /* cannot fail after validate */
        cfg_ok_mask |= 1u << j;
    }
    n_joints = (uint8_t)IJC_JOINT_CONFIG_N;
#endif
}

int main(void)
{
    static uint8_t chunk[256];
    size_t fill = 0;
    int overflow = 0;
    tr_init();
    boot_config();
    send(MSG_BOOT, 0u, 0u);   /* unsolicited "ready" frame: the host waits for it before HELLO */
    /* calibration: one empty window of each kind (host subtracts the overhead) */
    pil_probe_step_begin(); pil_probe_step_end();
    pil_probe_frame_begin(); pil_probe_frame_end();
    pil_probe_init_begin(); pil_probe_init_end();
    for (;;) {
        uint32_t got = tr_read(chunk, sizeof chunk), i;
        if (got == 0u) return 2;                 /* input closed: stop */
        for (i = 0; i < got; ++i) {
            uint8_t b = chunk[i];
            if (b == 0u) {
                if (overflow) send_error(PERR_OVERFLOW, 0u, 0xFFFFu, 0u);
                else if (fill > 0u && handle(rx_enc, fill)) return 0;
                fill = 0;
                overflow = 0;
            } else if (fill < sizeof rx_enc) {
                rx_enc[fill++] = b;
            } else {
                overflow = 1;
            }
        }
    }
}
