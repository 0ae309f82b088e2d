/* The fused control period of the rig (firmware_sim._stanford_c, glue: firmware_sim/fused.py).
 *
 * One call runs periods [k0, k1) of firmware_sim.rig.run_loop for nb scenarios of the 3-joint
 * Stanford plant with static drives, every step in the order and with the operations of the
 * reference (numpy) path of firmware_sim/rig.py and firmware_sim/plant.py:
 *
 *   1. motor state  pos = gear q, vel = gear qd                       (plant.motor_state)
 *   2. sensors      + seeded noise (drawn by the caller with the same generator), encoder
 *                   round(pos / q) q, tachometer ADC clip/round/clip       (rig._Sensors.read)
 *   3. servo batch  the servo input columns, then the csrc/ core's ijc_servo_step_batch through
 *                   the function pointer the servo bank gives (its own compiled build)
 *   4. DAC          clip/round/clip of the command, one-period hold when delay  (rig._Sensors.write)
 *   5. plant        amplifier sat(G v), joint torque A v - gear d, k RK4 substeps of the closed form
 *                   (stanford_rk4 above), t += h k; joint-limit detection      (plant.step)
 *   6. log row      every requested signal of period k (NULL: not recorded).
 *
 * Rounding: nearbyint() in the default rounding mode is round-half-to-even, numpy's np.round;
 * clamps are written as the comparisons numpy's maximum/minimum make (a NaN passes through).
 * No malloc, no I/O; the caller owns every buffer.
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef void (*fused_servo_step_fn)(void *servos, size_t n, const void *in, void *out, uint32_t *status);

#define FUSED_NJ 3
#define FUSED_MAX_OUT 16

typedef struct {
    /* sizes */
    size_t nb;                 /* scenarios */
    size_t n_steps;            /* N: periods of the whole run (row stride of the (N, nb, 3) arrays) */
    int k;                     /* RK4 substeps per period */
    double h;                  /* substep [s] */
    double hk;                 /* the period as the plant adds it to t: h * k [s] */
    /* plant */
    const double *gear;        /* (3,) motor rad per joint unit (1 without drives) */
    int drive;                 /* 0 none (input is the joint torque), 1 voltage, 2 current */
    const double *amp_gain;    /* (3,) G_v or G_i */
    const double *amp_lim;     /* (3,) v_supply or i_max */
    const double *torque_gain; /* (3,) joint torque per drive input */
    const double *damp;        /* (3,) joint damping */
    const double *coef;        /* closed-form coefficients, scenario b at coef + b coef_stride */
    size_t coef_stride;
    int need_q1;
    const double *qlo, *qhi;   /* (3,) joint limits */
    /* sensors */
    const double *enc_q;       /* (3,) encoder count [rad], 0: ideal joint; NULL: no encoder */
    const double *tach_lo, *tach_hi, *tach_lsb; /* (3,) each; lsb 0: ideal joint; NULL: none */
    const double *dac_lo, *dac_hi, *dac_lsb;
    int delay;
    /* servo bank */
    fused_servo_step_fn servo_step;
    void *servos;
    void *inp;                 /* (3 nb, in_cols) real_t */
    void *out;                 /* (3 nb, out_cols) real_t */
    uint32_t *st;              /* (3 nb,) */
    int real_is_float;
    int in_cols, out_cols, bus_max;
    /* per-run inputs (N, nb, 3), in order pos_d, vel_d, acc_d, jerk_d, v_ff and the motor-side load
     * torque (NULL: none); element (k, b, j) at src[a][k src_sk[a] + b src_sb[a] + j] (a batch
     * stride of 0: one row shared by every scenario, as a broadcast reference is) */
    const double *src[6];
    ptrdiff_t src_sk[6], src_sb[6];
    /* logs (N, nb, 3) each; NULL: not recorded */
    double *log_pos, *log_vel, *log_pos_meas, *log_vel_meas, *log_u_applied;
    uint32_t *log_status;
    double *log_out[FUSED_MAX_OUT]; /* servo output column c, NULL: not recorded */
} fused_cfg_t;

typedef struct {
    double *q, *qd;            /* (nb, 3) joint state, advanced in place */
    double *held;              /* (nb, 3) command held by the delay */
    double *drive_in;          /* (nb, 3) last drive input (amplifier output) */
    double *torque;            /* (nb, 3) scratch: joint torque of the period */
    double t;                  /* plant time [s] */
    int warned[FUSED_NJ];      /* joint limit already reported */
    long long lim_k[FUSED_NJ]; /* period of the first violation, -1: none yet */
    double lim_excess[FUSED_NJ], lim_t[FUSED_NJ];
} fused_state_t;

static double fused_clamp(double x, double lo, double hi)
{
    x = (x < lo) ? lo : x;      /* np.maximum(x, lo): NaN stays NaN */
    return (x > hi) ? hi : x;   /* np.minimum(x, hi) */
}

static double fused_quant(double x, double lo, double hi, double lsb)
{
    x = fused_clamp(x, lo, hi);
    x = nearbyint(x / lsb) * lsb;
    return fused_clamp(x, lo, hi);
}

static void fused_put(void *buf, int is_float, size_t idx, double v)
{
    if (is_float)
        ((float *)buf)[idx] = (float)v;
    else
        ((double *)buf)[idx] = v;
}

static double fused_get(const void *buf, int is_float, size_t idx)
{
    return is_float ? (double)((const float *)buf)[idx] : ((const double *)buf)[idx];
}

/* Periods [k0, k1).  pos_noise / vel_noise: (k1 - k0, nb, 3) samples or NULL.
 * Returns 0, or 1 + the period index at which an applied command was not finite (the state is
 * then that of the period's start, as the reference path raises there). */
long long fused_run(const fused_cfg_t *c, fused_state_t *s, size_t k0, size_t k1,
                    const double *pos_noise, const double *vel_noise)
{
    const size_t nb = c->nb, row = nb * FUSED_NJ;
    const int fl = c->real_is_float, ic = c->in_cols, oc = c->out_cols, NI = 7;
    size_t kk;
    for (kk = k0; kk < k1; ++kk) {
        const size_t base = kk * row;
        size_t b;
        int j, col;
        /* 1-3: sensors into the servo inputs */
        for (b = 0; b < nb; ++b) {
            double pm[FUSED_NJ], vm[FUSED_NJ];
            for (j = 0; j < FUSED_NJ; ++j) {
                const size_t i = b * FUSED_NJ + j, e = base + i;
                const double pos = c->gear[j] * s->q[i], vel = c->gear[j] * s->qd[i];
                double p = pos, v = vel;
                if (pos_noise) p = p + pos_noise[(kk - k0) * row + i];
                if (vel_noise) v = v + vel_noise[(kk - k0) * row + i];
                if (c->enc_q && c->enc_q[j] > 0.0) p = nearbyint(p / c->enc_q[j]) * c->enc_q[j];
                if (c->tach_lsb && c->tach_lsb[j] > 0.0)
                    v = fused_quant(v, c->tach_lo[j], c->tach_hi[j], c->tach_lsb[j]);
                pm[j] = p;
                vm[j] = v;
                if (c->log_pos) c->log_pos[e] = pos;
                if (c->log_vel) c->log_vel[e] = vel;
                if (c->log_pos_meas) c->log_pos_meas[e] = p;
                if (c->log_vel_meas) c->log_vel_meas[e] = v;
                {
                    const size_t r = i * (size_t)ic;
                    int a;
                    fused_put(c->inp, fl, r + 0, p);
                    fused_put(c->inp, fl, r + 1, v);
                    for (a = 0; a < 5; ++a)
                        fused_put(c->inp, fl, r + 2 + (size_t)a,
                                  c->src[a][(ptrdiff_t)kk * c->src_sk[a] + (ptrdiff_t)b * c->src_sb[a] + j]);
                }
            }
            if (c->bus_max) {
                int jj;
                for (j = 0; j < FUSED_NJ; ++j) {
                    const size_t r = (b * FUSED_NJ + j) * (size_t)ic;
                    for (jj = 0; jj < FUSED_NJ; ++jj) {
                        fused_put(c->inp, fl, r + NI + jj, pm[jj]);
                        fused_put(c->inp, fl, r + NI + c->bus_max + jj, vm[jj]);
                    }
                }
            }
        }
        c->servo_step(c->servos, row, c->inp, c->out, c->st);
        if (c->log_status) memcpy(c->log_status + base, c->st, row * sizeof(uint32_t));
        for (col = 0; col < oc && col < FUSED_MAX_OUT; ++col) {
            double *dst = c->log_out[col];
            size_t i;
            if (!dst) continue;
            for (i = 0; i < row; ++i) dst[base + i] = fused_get(c->out, fl, i * (size_t)oc + col);
        }
        /* 4-5: DAC, hold, amplifier, joint torque */
        for (b = 0; b < row; ++b) {
            const int jn = (int)(b % FUSED_NJ);
            double u = fused_get(c->out, fl, b * (size_t)oc), applied, din, tq;
            if (c->dac_lsb && c->dac_lsb[jn] > 0.0)
                u = fused_quant(u, c->dac_lo[jn], c->dac_hi[jn], c->dac_lsb[jn]);
            if (c->delay) {
                applied = s->held[b];
                s->held[b] = u;
            } else {
                applied = u;
            }
            if (!isfinite(applied)) return (long long)kk + 1;
            if (c->log_u_applied) c->log_u_applied[base + b] = applied;
            din = applied;
            if (c->drive) din = fused_clamp(c->amp_gain[jn] * applied, -c->amp_lim[jn], c->amp_lim[jn]);
            s->drive_in[b] = din;
            tq = din * c->torque_gain[jn];
            if (c->src[5])
                tq = tq + (-c->gear[jn]) * c->src[5][(ptrdiff_t)kk * c->src_sk[5]
                                                     + (ptrdiff_t)(b / FUSED_NJ) * c->src_sb[5] + jn];
            s->torque[b] = tq;
        }
        stanford_rk4(nb, c->k, c->h, c->coef, c->coef_stride, c->need_q1, c->damp, s->torque, s->q, s->qd);
        s->t += c->hk;
        /* joint limits: the first period each joint leaves them (over the batch) */
        for (j = 0; j < FUSED_NJ; ++j) {
            double lo_min, hi_max;
            int out_of = 0;
            if (s->warned[j]) continue;
            lo_min = s->q[j];
            hi_max = s->q[j];
            for (b = 0; b < nb; ++b) {
                const double x = s->q[b * FUSED_NJ + j];
                if (x < c->qlo[j] || x > c->qhi[j]) out_of = 1;
                if (x < lo_min) lo_min = x;
                if (x > hi_max) hi_max = x;
            }
            if (out_of) {
                const double a = c->qlo[j] - lo_min, z = hi_max - c->qhi[j];
                s->warned[j] = 1;
                s->lim_k[j] = (long long)kk;
                s->lim_excess[j] = a > z ? a : z;
                s->lim_t[j] = s->t;
            }
        }
    }
    return 0;
}
