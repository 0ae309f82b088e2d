/*
 * adapt.h -- CONFIG extension blocks: the adaptive velocity loop on the wire.
 *
 * A CONFIG record (124 bytes, see main.c decode_cfg and docs/porting.md) ends
 * with  u8 ext | u8 0 | u16 ext_len  followed by ext_len bytes of an
 * extension block.  ext = 0: none (ext_len must be 0).  ext = 1 (FW_EXT_ADAPTIVE):
 * the adaptive sub-config ijc_servo_cfg_t.adaptive, decoded field by field by
 * fw_ext_decode into the servo config; ijc_servo_init then validates the whole
 * config on the target (the ijc_err_t code goes back to the host).
 *
 * Adaptive block, format version FW_ADAPT_BLOCK_VERSION, FW_ADAPT_BLOCK_BYTES
 * bytes, little-endian, f32 = IEEE-754 binary32 (never a struct image):
 *    0 u8  block format version (2)         1 u8  model (1, 2, 3)
 *    2 u8  n_joints                         3 u8  joint
 *    4 u8  rls.form                         5 u8  rls.bound
 *    6 u8  init                             7 u8  joint_side (bool 0/1)
 *    8 u8  learn_closed (bool 0/1)          9 u8  rls.fact (0 full, 1 U-D)
 *   10 u8  0   11 u8 0
 *   12 u32 learn_hold                      16 u32 learn_seed
 *   20 f32 x 16: c_R1 rls.lambda rls.sigma rls.trace_max rls.reset_sigma
 *                rls.dead_zone b0_min b0_max J B_v K_t K_B R_m n_gear
 *                learn_amp learn_time
 * (rls.n, rls.b0_index, rls.b0_min/max are derived from the model by the core
 * and are not sent.)  A scheme-ADAPTIVE record without this block, a wrong
 * version or length, a bool not 0/1 or non-zero padding is a FIELD error
 * (detail 0x2xx, see fw_ext_decode); value ranges are ijc_servo_init's job.
 */
#ifndef IJC_FW_ADAPT_H
#define IJC_FW_ADAPT_H
#include <stdint.h>
#include "ijc_rt.h"

#define FW_EXT_NONE            0u
#define FW_EXT_ADAPTIVE        1u
#define FW_N_EXT               2u     /* ids 0 .. FW_N_EXT-1 are accepted */
#define FW_EXT_MAX             128u   /* largest extension block [bytes] */
#define FW_ADAPT_BLOCK_VERSION 2u   /* 2: byte 9 = rls.fact */
#define FW_ADAPT_BLOCK_BYTES   84u    /* 20 + 16 x 4 */

/* Decode extension `id` with `len` bytes into *c (after decode_cfg filled the
 * rest).  Returns 0, or the FIELD-error detail:
 *   0x201 unknown extension id, 0x202 ext 0 with a non-empty block,
 *   0x203 block longer than FW_EXT_MAX, 0x204 adaptive block: wrong length,
 *   0x205 wrong block version, 0x206 bool not 0/1, 0x207 padding not 0,
 *   0x208 scheme ADAPTIVE without an adaptive block. */
uint16_t fw_ext_decode(ijc_servo_cfg_t *c, uint8_t id, const uint8_t *blk, uint16_t len);
#endif
