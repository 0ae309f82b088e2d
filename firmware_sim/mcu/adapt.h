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
 * fw_model_config(), its state in fw_model_t, and the two step functions; the
 * instruction-count window `step` covers only ijc_servo_step, a model gets its
 * own window so that the report can list it separately.
 */
#ifndef IJC_FW_ADAPT_H
#define IJC_FW_ADAPT_H
#include <stdint.h>
#include "ijc_rt.h"

#define FW_MODEL_NONE 0u
#define FW_N_MODELS   1u   /* ids 0 .. FW_N_MODELS-1 are accepted */

typedef struct {
    uint8_t id;            /* FW_MODEL_* */
} fw_model_t;

/* Validate and install model `id` with `len` parameter bytes for joint j.
 * Returns 0, or a protocol FIELD error detail (non-zero). */
uint16_t fw_model_config(fw_model_t *m, uint8_t id, const uint8_t *params, uint16_t len);
void fw_model_reset(fw_model_t *m, real_t pos0);
void fw_model_pre_step(fw_model_t *m, ijc_servo_in_t *in);
void fw_model_post_step(fw_model_t *m, const ijc_servo_in_t *in, const ijc_servo_out_t *out,
                        uint32_t status);
#endif
