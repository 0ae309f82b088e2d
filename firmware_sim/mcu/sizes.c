/* sizes.c -- compiled for the target only so that `arm-none-eabi-nm -S` reports
 * the target's sizeof of the public structs (symbol size = sizeof) for the
 * cross report.  Never linked. */
#include <stddef.h>
#include "ijc_rt.h"
#include "adapt.h"

#define SZ(name, expr) const unsigned char sz_##name[(expr)] = { 0 }

SZ(ijc_servo_t, sizeof(ijc_servo_t));
SZ(ijc_servo_state_t, sizeof(ijc_servo_state_t));
SZ(ijc_servo_cfg_t, sizeof(ijc_servo_cfg_t));
SZ(ijc_pi_t, sizeof(ijc_pi_t));
SZ(ijc_sat_t, sizeof(ijc_sat_t));
SZ(ijc_svf_t, sizeof(ijc_svf_t));
SZ(ijc_servo_params_t, sizeof(ijc_servo_params_t));
SZ(ijc_lim_t, sizeof(ijc_lim_t));
SZ(svf_matrices, 15 * sizeof(real_t));   /* Ad 2x2, Bd 2, Cd 3x2, Dd 3 */
SZ(gains, 12 * sizeof(real_t));          /* pg_e pg_de pg_dde sp_d ff_p ff_v ff_a ff_uv ff_ua kp ki kt */
SZ(tail, sizeof(ijc_servo_t) - offsetof(ijc_servo_t, ok));
SZ(ijc_servo_in_t, sizeof(ijc_servo_in_t));
SZ(ijc_vsa_t, sizeof(ijc_vsa_t));        /* one VSA command block (vsa_fw.c holds FW_VSA_MAX) */
SZ(ijc_servo_out_t, sizeof(ijc_servo_out_t));
SZ(enum_ijc_scheme_t, sizeof(ijc_scheme_t));
SZ(bool_t, sizeof(bool));
/* live (evolving) state per scheme: integrator, filter, the limiters the scheme
 * uses (sat_u always; sat_v for 2, 3; sat_a for 3), last command, fault word */
#define LIVE(nsat) (sizeof(ijc_servo_pi_state_t) + sizeof(ijc_servo_svf_state_t) + \
                    (nsat) * sizeof(ijc_sat_state_t) + sizeof(real_t) + sizeof(uint32_t))
SZ(live_scheme1, LIVE(1));
SZ(live_scheme2, LIVE(2));
SZ(live_scheme3, LIVE(3));
/* the adaptive block of issue 5: caller-owned storage attached to adaptive
 * servos only (ijc_servo_attach_adaptive); a fixed-gain servo is ijc_servo_t alone */
SZ(ijc_adapt_t, sizeof(ijc_adapt_t));
SZ(ijc_adapt_state_t, sizeof(ijc_adapt_state_t));
SZ(ijc_adapt_cfg_t, sizeof(ijc_adapt_cfg_t));
SZ(ijc_adapt_kept_t, sizeof(ijc_adapt_kept_t));   /* the config fields ijc_adapt_t keeps */
SZ(ijc_rls_t, sizeof(ijc_rls_t));
SZ(ijc_rls_state_t, sizeof(ijc_rls_state_t));
SZ(servo_without_adapt, sizeof(ijc_servo_t));
SZ(rls_max, IJC_RLS_MAX);
/* evolving state of an adaptive servo: the servo's own (SVF, limiters, last
 * command, fault word) + the adaptive loop's (RLS theta, F, regressor, bus history) */
SZ(live_adaptive, sizeof(ijc_servo_state_t) + sizeof(ijc_adapt_state_t));
