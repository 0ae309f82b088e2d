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
 * Rounding: rint() in the default rounding mode is round-half-to-even, numpy's np.round;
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
    size_t servo_size;         /* sizeof(ijc_servo_t) of the bank's build: row stride of servos */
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
    x = rint(x / lsb) * lsb;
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

/* One period for scenarios [b0, b1): sensors, servo step, DAC/hold, drive, RK4, log rows, and the
 * running minimum/maximum of each joint over these scenarios (for the limit check).  Returns 0, or
 * 1 when an applied command is not finite. */
static int fused_block(const fused_cfg_t *c, fused_state_t *s, size_t kk, size_t k0, size_t b0, size_t b1,
                       const double *pos_noise, const double *vel_noise, double *qmin, double *qmax)
{
    const size_t row = c->nb * FUSED_NJ, base = kk * row, i0 = b0 * FUSED_NJ, n = (b1 - b0) * FUSED_NJ;
    const size_t rsz = c->real_is_float ? sizeof(float) : sizeof(double);
    const int fl = c->real_is_float, ic = c->in_cols, oc = c->out_cols, NI = 7;
    size_t b, i;
    int j, col;
    /* 1-3: sensors into the servo inputs */
    for (b = b0; b < b1; ++b) {
        double pm[FUSED_NJ], vm[FUSED_NJ];
        for (j = 0; j < FUSED_NJ; ++j) {
            const size_t e = base + b * FUSED_NJ + j, r = (b * FUSED_NJ + j) * (size_t)ic;
            const size_t ii = b * FUSED_NJ + j;
            const double pos = c->gear[j] * s->q[ii], vel = c->gear[j] * s->qd[ii];
            double p = pos, v = vel;
            int a;
            if (pos_noise) p = p + pos_noise[(kk - k0) * row + ii];
            if (vel_noise) v = v + vel_noise[(kk - k0) * row + ii];
            if (c->enc_q && c->enc_q[j] > 0.0) p = rint(p / c->enc_q[j]) * c->enc_q[j];
            if (c->tach_lsb && c->tach_lsb[j] > 0.0)
                v = fused_quant(v, c->tach_lo[j], c->tach_hi[j], c->tach_lsb[j]);
            pm[j] = p;
            vm[j] = v;
            if (c->log_pos) c->log_pos[e] = pos;
            if (c->log_vel) c->log_vel[e] = vel;
            if (c->log_pos_meas) c->log_pos_meas[e] = p;
            if (c->log_vel_meas) c->log_vel_meas[e] = v;
            fused_put(c->inp, fl, r + 0, p);
            fused_put(c->inp, fl, r + 1, v);
            for (a = 0; a < 5; ++a)
                fused_put(c->inp, fl, r + 2 + (size_t)a,
                          c->src[a][(ptrdiff_t)kk * c->src_sk[a] + (ptrdiff_t)b * c->src_sb[a] + j]);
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
    /* the servos of these scenarios: rows [i0, i0 + n) of the bank (servos are independent) */
    c->servo_step((char *)c->servos + i0 * c->servo_size, n, (const char *)c->inp + i0 * (size_t)ic * rsz,
                  (char *)c->out + i0 * (size_t)oc * rsz, c->st + i0);
    if (c->log_status) memcpy(c->log_status + base + i0, c->st + i0, n * sizeof(uint32_t));
    for (col = 0; col < oc && col < FUSED_MAX_OUT; ++col) {
        double *dst = c->log_out[col];
        if (!dst) continue;
        for (i = i0; i < i0 + n; ++i) dst[base + i] = fused_get(c->out, fl, i * (size_t)oc + col);
    }
    /* 4-5: DAC, hold, amplifier, joint torque */
    for (i = i0; i < i0 + n; ++i) {
        const int jn = (int)(i % FUSED_NJ);
        double u = fused_get(c->out, fl, i * (size_t)oc), applied, din, tq;
        if (c->dac_lsb && c->dac_lsb[jn] > 0.0)
            u = fused_quant(u, c->dac_lo[jn], c->dac_hi[jn], c->dac_lsb[jn]);
        if (c->delay) {
            applied = s->held[i];
            s->held[i] = u;
        } else {
            applied = u;
        }
        if (!isfinite(applied)) return 1;
        if (c->log_u_applied) c->log_u_applied[base + i] = applied;
        din = applied;
        if (c->drive) din = fused_clamp(c->amp_gain[jn] * applied, -c->amp_lim[jn], c->amp_lim[jn]);
        s->drive_in[i] = din;
        tq = din * c->torque_gain[jn];
        if (c->src[5])
            tq = tq + (-c->gear[jn]) * c->src[5][(ptrdiff_t)kk * c->src_sk[5]
                                                 + (ptrdiff_t)(i / FUSED_NJ) * c->src_sb[5] + jn];
        s->torque[i] = tq;
    }
    stanford_rk4(b1 - b0, c->k, c->h, c->coef + b0 * c->coef_stride, c->coef_stride, c->need_q1, c->damp,
                 s->torque + i0, s->q + i0, s->qd + i0);
    for (b = b0; b < b1; ++b)
        for (j = 0; j < FUSED_NJ; ++j) {
            const double x = s->q[b * FUSED_NJ + j];
            if (x < qmin[j]) qmin[j] = x;
            if (x > qmax[j]) qmax[j] = x;
        }
    return 0;
}

/* Periods [k0, k1).  pos_noise / vel_noise: (k1 - k0, nb, 3) samples or NULL.  Each period runs
 * block by block (FUSED_BLK scenarios: their inputs, servo rows and state stay in cache); the
 * scenarios are independent, so the blocking changes no result.  Returns 0, or 1 + the period
 * index at which an applied command was not finite (the reference path raises there). */
long long fused_run(const fused_cfg_t *c, fused_state_t *s, size_t k0, size_t k1,
                    const double *pos_noise, const double *vel_noise)
{
    enum { FUSED_BLK = 64 };
    size_t kk;
    for (kk = k0; kk < k1; ++kk) {
        double qmin[FUSED_NJ] = {INFINITY, INFINITY, INFINITY}, qmax[FUSED_NJ] = {-INFINITY, -INFINITY, -INFINITY};
        size_t b0;
        int j;
        for (b0 = 0; b0 < c->nb; b0 += FUSED_BLK) {
            const size_t b1 = c->nb - b0 < FUSED_BLK ? c->nb : b0 + FUSED_BLK;
            if (fused_block(c, s, kk, k0, b0, b1, pos_noise, vel_noise, qmin, qmax)) return (long long)kk + 1;
        }
        s->t += c->hk;
        /* joint limits: the first period each joint leaves them (over the batch); NaN never counts,
         * as in the reference path's comparisons */
        for (j = 0; j < FUSED_NJ; ++j) {
            if (s->warned[j] || !(qmin[j] < c->qlo[j] || qmax[j] > c->qhi[j])) continue;
            {
                const double a = c->qlo[j] - qmin[j], z = qmax[j] - c->qhi[j];
                s->warned[j] = 1;
                s->lim_k[j] = (long long)kk;
                s->lim_excess[j] = a > z ? a : z;
                s->lim_t[j] = s->t;
            }
        }
    }
    return 0;
}
