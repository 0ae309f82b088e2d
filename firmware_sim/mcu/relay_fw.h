/*
 * relay_fw.h -- the relay autotune block (csrc/ijc_relay.c, ijc_relay_*) on the wire.
 *
 * The firmware holds FW_RELAY_MAX blocks, all with one configuration.  Frames (proto.h):
 *
 *   RELAY_CONFIG 0x0C  request, FW_RELAY_CFG_BYTES = 32 bytes:
 *       0 u8 n (1..FW_RELAY_MAX)  1 u8 n_cycles  2 u8 skip_cycles  3 u8 0
 *       4 f32 x 6: d bias u_max hyst e_max tol   28 u32 max_steps   | f32 T at 32 (36 bytes in all)
 *     reply 0x8C:  u8 n | u8 0 | u16 ijc_err_t of ijc_relay_validate
 *     Transactional: validated on the target first; only a valid config (re)initialises blocks
 *     0..n-1 and sets the count; a rejected one leaves the running blocks as they were.
 *   RELAY_STEP 0x0D  request: u8 n | u8 op | u16 0 | n x f32 e
 *       op 0 (FW_RELAY_OP_STEP): ijc_relay_step of each block (e must be finite bits: any f32);
 *       op 1 (FW_RELAY_OP_RESET): ijc_relay_reset of each block (e must be 0)
 *     reply 0x8D:  u8 n | u8 op | u16 0 | n x (f32 u period amplitude, u32 cycles, u32 flags)
 *     n must equal the configured count; before a valid RELAY_CONFIG it is a STATE error.
 * Each ijc_relay_step runs inside the "step" instruction-count window (probe.c), so a counted
 * run with relay frames only measures the relay step.
 * Field errors (ERROR frame FIELD, nothing changes): 0x401 padding not 0, 0x402 n outside
 * 1..FW_RELAY_MAX, 0x403 unknown op, 0x404 reset with a non-zero e.
 */
#ifndef IJC_FW_RELAY_H
#define IJC_FW_RELAY_H
#include <stdint.h>

#define FW_RELAY_MAX        6u     /* relay blocks the firmware holds (one per joint) */
#define FW_RELAY_CFG_BYTES  36u    /* RELAY_CONFIG payload */
#define FW_RELAY_IN_BYTES   4u     /* per block in a RELAY_STEP request: e */
#define FW_RELAY_OUT_BYTES  20u    /* per block in a RELAY_STEP reply: 3 f32 + 2 u32 */
#define FW_RELAY_OP_STEP    0u
#define FW_RELAY_OP_RESET   1u
#define FW_RELAY_REPLY_MAX  (4u + FW_RELAY_MAX * FW_RELAY_OUT_BYTES)
#define FW_RELAY_REQ_MAX    (FW_RELAY_CFG_BYTES > 4u + FW_RELAY_MAX * FW_RELAY_IN_BYTES ? \
                             FW_RELAY_CFG_BYTES : 4u + FW_RELAY_MAX * FW_RELAY_IN_BYTES)

/* Handle one RELAY_CONFIG / RELAY_STEP request (framed, CRC- and sequence-checked payload).
 * Returns 0 with the reply payload in reply[0 .. *reply_len), or a PERR_* code with *detail
 * having changed nothing. */
uint8_t fw_relay_request(uint8_t type, const uint8_t *rq, uint16_t len, uint8_t *reply,
                         uint16_t *reply_len, uint16_t *detail);
#endif
