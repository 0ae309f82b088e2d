/*
 * adapt.h -- hook for adaptive models (issue 5; none implemented yet).
 *
 * A model is selected per joint in the CONFIG frame (byte `model`, followed by
 * a length-prefixed parameter block, see docs/porting.md "wire format").  The
 * firmware calls, for every joint and every STEP frame:
 *     fw_model_pre_step(j, &in)            -- may write in.v_ff (feedforward V)
 *     st = ijc_servo_step(&servo[j], &in, &out)
 *     fw_model_post_step(j, &in, &out, st) -- may update its estimates
 * Model 0 ("none") does nothing.  Adding a model = a new id in
 * fw_model_config() (decoding its parameter block into the servo config and/or
 * fw_model_t), and, if it runs outside ijc_servo_step, the two step functions; the
 * instruction-count window `step` covers only ijc_servo_step, a model gets its
 * own window so that the report can list it separately.
 */
#ifndef IJC_FW_ADAPT_H
#define IJC_FW_ADAPT_H
#include <stdint.h>
#include "ijc_rt.h"

#define FW_MODEL_NONE 0u
#define FW_MODEL_PARAM_MAX 128u   /* largest model parameter block [bytes] */
#define FW_N_MODELS   1u   /* ids 0 .. FW_N_MODELS-1 are accepted */

typedef struct {
    uint8_t id;            /* FW_MODEL_* */
} fw_model_t;

/* Decode model `id` with `len` parameter bytes for one joint: store what the
 * firmware keeps in *m and write the model's part of the servo config into *c
 * (for the csrc adaptive scheme: c->scheme's adaptive block, decoded field by
 * field like the rest of the record); ijc_servo_init then validates it all.
 * Returns 0, or non-zero when the block is malformed (FIELD error). */
uint16_t fw_model_config(fw_model_t *m, ijc_servo_cfg_t *c, uint8_t id, const uint8_t *params,
                         uint16_t len);
void fw_model_reset(fw_model_t *m, real_t pos0);
void fw_model_pre_step(fw_model_t *m, ijc_servo_in_t *in);
void fw_model_post_step(fw_model_t *m, const ijc_servo_in_t *in, const ijc_servo_out_t *out,
                        uint32_t status);
#endif
