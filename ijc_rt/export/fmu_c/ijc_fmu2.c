/*
 * ijc_fmu2.c -- FMI 2.0 co-simulation wrapper around the ijc_rt servo core (docs/fmu.md).
 *
 * Not generated: the same file goes into every FMU.  What differs per FMU comes from the
 * generated "ijc_fmu_model.h" (ijc-rt export-fmu): the joint configs (joint_config.h, as
 * ijc-rt export-c writes them), the period T, the GUID and the variable table, whose index IS the
 * value reference.  modelDescription.xml is generated from the same table.
 *
 * Semantics:
 *  - one communication step = n whole control periods, n = h / T; a step h that is not an
 *    integer multiple of T (relative mismatch > IJC_FMU_STEP_RTOL) is refused with fmi2Error and
 *    a log message, and changes nothing;
 *  - the inputs are sampled and held over the n periods (set before fmi2DoStep);
 *  - the outputs are those of the last period; the status word is the bitwise OR of the n
 *    periods' status words (a saturation in any of them shows);
 *  - a fault the core latches (non-finite or out-of-range input, non-finite intermediate) keeps
 *    the core's behaviour (safe output, FAULT bits in the status word); the step returns
 *    fmi2Warning once, when the fault first latches, and logs the joint, time and offending inputs.
 *
 * Memory: one instance = one allocateMemory(1, sizeof(ijc_fmu_t)) from the environment's
 * callbacks, released with freeMemory in fmi2FreeInstance.  No other heap use; no globals
 * except the const tables, so instances never share state.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "ijc_fmu_model.h"   /* before ijc_rt.h: it fixes real_t (IJC_REAL_FLOAT) */
#include "ijc_rt.h"
#include "fmi2Functions.h"

#if IJC_REAL_IS_FLOAT != IJC_FMU_FLOAT
#error "ijc_fmu_model.h and the core disagree on real_t: compile every file with the same IJC_REAL_FLOAT"
#endif

/* relative tolerance of the "h is a multiple of T" test: decimal step sizes such as 0.03 differ from
 * 3 * 0.01 by a few ulps (~1e-16 relative); a real mismatch is at least T/2 away */
#define IJC_FMU_STEP_RTOL 1e-9

enum { ST_INSTANTIATED, ST_INIT, ST_STEP, ST_TERMINATED };

typedef struct {
    fmi2CallbackFunctions cb;
    char                  name[128];
    int                   state;
    int                   logging;
    double                t0;          /* startTime of fmi2SetupExperiment [s] */
    uint64_t              k;           /* control periods done since initialization */
    ijc_servo_t           servo[IJC_FMU_N_JOINTS];
    ijc_adapt_t           adapt[IJC_FMU_N_JOINTS];
    ijc_servo_in_t        in[IJC_FMU_N_JOINTS];
    ijc_servo_out_t       out[IJC_FMU_N_JOINTS];
    uint32_t              st[IJC_FMU_N_JOINTS];      /* status word of the last communication step */
    uint32_t              st1[IJC_FMU_N_JOINTS];     /* status word of one period */
    uint32_t              fault[IJC_FMU_N_JOINTS];   /* FAULT bits already reported */
    real_t                pos0[IJC_FMU_N_JOINTS];
} ijc_fmu_t;

#define NVARS (sizeof(IJC_FMU_VARS) / sizeof(IJC_FMU_VARS[0]))

static void logf_(const ijc_fmu_t *c, fmi2Status s, const char *cat, const char *fmt, double a, double b,
                  double d)
{
    if (!c || !c->cb.logger) return;
    if (s == fmi2OK && !c->logging) return;     /* errors and warnings are always reported */
    c->cb.logger(c->cb.componentEnvironment, c->name, s, cat, fmt, a, b, d);
}

static fmi2Status refuse(const ijc_fmu_t *c, const char *fn, const char *why)
{
    if (c && c->cb.logger)
        c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError", "%s: %s", fn, why);
    return fmi2Error;
}

/* configure every servo from the exported configs and reset it at its pos0 */
static int configure(ijc_fmu_t *c)
{
    size_t j;
    memset(c->servo, 0, sizeof c->servo);
    memset(c->adapt, 0, sizeof c->adapt);
    memset(c->in, 0, sizeof c->in);
    memset(c->out, 0, sizeof c->out);
    memset(c->st, 0, sizeof c->st);
    memset(c->fault, 0, sizeof c->fault);
    for (j = 0; j < IJC_FMU_N_JOINTS; ++j) {
        ijc_err_t e;
        if (IJC_JOINT_CONFIG_ADAPTIVE_MASK & (1u << j)) ijc_servo_attach_adaptive(&c->servo[j], &c->adapt[j]);
        e = ijc_servo_init(&c->servo[j], &ijc_joint_config[j]);
        if (e != IJC_OK) {
            if (c->cb.logger)
                c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError",
                             "joint %d: the core refused its exported config (ijc_err_t %d)", (int)j + 1, (int)e);
            return 0;
        }
        c->pos0[j] = (real_t)IJC_FMU_POS0[j];
    }
    c->k = 0;
    return 1;
}

/* ---- common functions ------------------------------------------------------------------ */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n, const fmi2String cats[])
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    (void)n; (void)cats;
    if (!c) return fmi2Error;
    c->logging = on ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean loggingOn)
{
    ijc_fmu_t *c;
    (void)resources; (void)visible;
    if (!cb || !cb->allocateMemory || !cb->freeMemory) return NULL;
    if (type != fmi2CoSimulation) {
        if (cb->logger)
            cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                       "fmi2Instantiate: this FMU is co-simulation only (fmi2CoSimulation)");
        return NULL;
    }
    if (!guid || strcmp(guid, IJC_FMU_GUID) != 0) {
        if (cb->logger)
            cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                       "fmi2Instantiate: GUID %s does not match this binary's %s", guid ? guid : "(null)",
                       IJC_FMU_GUID);
        return NULL;
    }
    c = (ijc_fmu_t *)cb->allocateMemory(1, sizeof(ijc_fmu_t));
    if (!c) return NULL;
    memset(c, 0, sizeof *c);
    c->cb = *cb;
    if (name) {
        strncpy(c->name, name, sizeof c->name - 1);
        c->name[sizeof c->name - 1] = '\0';
    }
    c->logging = loggingOn ? 1 : 0;
    if (!configure(c)) {
        cb->freeMemory(c);
        return NULL;
    }
    c->state = ST_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    if (c) c->cb.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean stopDefined, fmi2Real tstop)
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)tstop;
    if (!c) return fmi2Error;
    if (c->state != ST_INSTANTIATED) return refuse(c, "fmi2SetupExperiment", "only before initialization");
    if (!isfinite(t0)) return refuse(c, "fmi2SetupExperiment", "startTime is not finite");
    c->t0 = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    if (!c) return fmi2Error;
    if (c->state != ST_INSTANTIATED) return refuse(c, "fmi2EnterInitializationMode", "not in the instantiated state");
    c->state = ST_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    size_t j;
    if (!c) return fmi2Error;
    if (c->state != ST_INIT) return refuse(c, "fmi2ExitInitializationMode", "not in initialization mode");
    for (j = 0; j < IJC_FMU_N_JOINTS; ++j) ijc_servo_reset(&c->servo[j], c->pos0[j]);
    c->k = 0;
    c->state = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    if (!c) return fmi2Error;
    c->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    if (!c) return fmi2Error;
    if (!configure(c)) return fmi2Error;
    c->t0 = 0.0;
    c->state = ST_INSTANTIATED;
    return fmi2OK;
}

/* ---- get / set ------------------------------------------------------------------------- */
static const ijc_fmu_var_t *var(const ijc_fmu_t *c, fmi2ValueReference vr, int type, const char *fn)
{
    if (vr >= NVARS || IJC_FMU_VARS[vr].type != type) {
        if (c->cb.logger)
            c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError",
                         "%s: value reference %u is not a variable of this type", fn, (unsigned)vr);
        return NULL;
    }
    return &IJC_FMU_VARS[vr];
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    size_t i;
    if (!c || (n && (!vr || !value))) return fmi2Error;
    for (i = 0; i < n; ++i) {
        const ijc_fmu_var_t *v = var(c, vr[i], IJC_FMU_REAL, "fmi2GetReal");
        if (!v) return fmi2Error;
        switch (v->kind) {
        case IJC_FMU_K_IN:   value[i] = (fmi2Real)((const real_t *)&c->in[v->joint])[v->col]; break;
        case IJC_FMU_K_OUT:  value[i] = (fmi2Real)((const real_t *)&c->out[v->joint])[v->col]; break;
        case IJC_FMU_K_POS0: value[i] = (fmi2Real)c->pos0[v->joint]; break;
        case IJC_FMU_K_CFG:  value[i] = (fmi2Real)*v->cfg; break;
        default: return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    size_t i;
    if (!c || (n && (!vr || !value))) return fmi2Error;
    for (i = 0; i < n; ++i) {
        const ijc_fmu_var_t *v = var(c, vr[i], IJC_FMU_INTEGER, "fmi2GetInteger");
        if (!v) return fmi2Error;
        if (v->kind == IJC_FMU_K_STATUS) value[i] = (fmi2Integer)c->st[v->joint];
        else if (v->kind == IJC_FMU_K_CFG) value[i] = (fmi2Integer)v->ival;
        else return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[])
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    size_t i;
    if (!c || (n && (!vr || !value))) return fmi2Error;
    for (i = 0; i < n; ++i) {
        const ijc_fmu_var_t *v = var(c, vr[i], IJC_FMU_BOOLEAN, "fmi2GetBoolean");
        if (!v) return fmi2Error;
        if (v->kind == IJC_FMU_K_BIT) value[i] = (c->st[v->joint] & (uint32_t)v->ival) ? fmi2True : fmi2False;
        else if (v->kind == IJC_FMU_K_CFG) value[i] = v->ival ? fmi2True : fmi2False;
        else return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2String value[])
{
    (void)vr; (void)value;
    return n ? refuse((ijc_fmu_t *)comp, "fmi2GetString", "this FMU has no String variables") : fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    size_t i;
    if (!c || (n && (!vr || !value))) return fmi2Error;
    for (i = 0; i < n; ++i) {          /* check every reference first: a refused call changes nothing */
        const ijc_fmu_var_t *v = var(c, vr[i], IJC_FMU_REAL, "fmi2SetReal");
        if (!v) return fmi2Error;
        if (v->kind == IJC_FMU_K_POS0 && c->state != ST_INSTANTIATED && c->state != ST_INIT)
            return refuse(c, "fmi2SetReal", "the pos0 parameters are fixed: set them before initialization ends");
        if (v->kind != IJC_FMU_K_IN && v->kind != IJC_FMU_K_POS0)
            return refuse(c, "fmi2SetReal", "only inputs and the pos0 parameters can be set "
                          "(outputs and the configuration are read-only)");
    }
    for (i = 0; i < n; ++i) {
        const ijc_fmu_var_t *v = &IJC_FMU_VARS[vr[i]];
        if (v->kind == IJC_FMU_K_IN) ((real_t *)&c->in[v->joint])[v->col] = (real_t)value[i];
        else c->pos0[v->joint] = (real_t)value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[])
{
    (void)vr; (void)value;
    return n ? refuse((ijc_fmu_t *)comp, "fmi2SetInteger", "the Integer variables (status, config) are read-only")
             : fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[])
{
    (void)vr; (void)value;
    return n ? refuse((ijc_fmu_t *)comp, "fmi2SetBoolean", "the Boolean variables (status bits, config) are read-only")
             : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2String value[])
{
    (void)vr; (void)value;
    return n ? refuse((ijc_fmu_t *)comp, "fmi2SetString", "this FMU has no String variables") : fmi2OK;
}

/* ---- not supported (capability flags false in modelDescription.xml) -------------------- */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{ (void)s; return refuse((ijc_fmu_t *)c, "fmi2GetFMUstate", "not supported (canGetAndSetFMUstate=false)"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s)
{ (void)s; return refuse((ijc_fmu_t *)c, "fmi2SetFMUstate", "not supported (canGetAndSetFMUstate=false)"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{ (void)s; return refuse((ijc_fmu_t *)c, "fmi2FreeFMUstate", "not supported (canGetAndSetFMUstate=false)"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n)
{ (void)s; (void)n; return refuse((ijc_fmu_t *)c, "fmi2SerializedFMUstateSize", "not supported"); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{ (void)s; (void)b; (void)n; return refuse((ijc_fmu_t *)c, "fmi2SerializeFMUstate", "not supported"); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s)
{ (void)s; (void)b; (void)n; return refuse((ijc_fmu_t *)c, "fmi2DeSerializeFMUstate", "not supported"); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return refuse((ijc_fmu_t *)c, "fmi2GetDirectionalDerivative", "not supported (providesDirectionalDerivative=false)");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)order; (void)value;
    return n ? refuse((ijc_fmu_t *)c, "fmi2SetRealInputDerivatives", "not supported (canInterpolateInputs=false: "
                      "the inputs are sampled and held)") : fmi2OK;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)order; (void)value;
    return n ? refuse((ijc_fmu_t *)c, "fmi2GetRealOutputDerivatives", "not supported (maxOutputDerivativeOrder=0)")
             : fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c)
{ return refuse((ijc_fmu_t *)c, "fmi2CancelStep", "not supported (canRunAsynchronuously=false)"); }

/* ---- the step -------------------------------------------------------------------------- */
static void report_fault(ijc_fmu_t *c, size_t j, double t)
{
    const ijc_servo_cfg_t *cfg = &ijc_joint_config[j];
    const real_t *x = (const real_t *)&c->in[j];
    uint32_t w = c->st[j];
    size_t m;
    if (!c->cb.logger) return;
    c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Warning, "logFault",
                 "joint %d: fault latched in the communication step from t = %.9g s: status 0x%08lx%s%s%s; the "
                 "servo holds its safe output until fmi2Reset", (int)j + 1, t, (unsigned long)w,
                 (w & IJC_ST_FAULT_INPUT) ? " fault_input (a non-finite or out-of-range input)" : "",
                 (w & IJC_ST_FAULT_NUMERIC) ? " fault_numeric (a non-finite intermediate)" : "",
                 (w & IJC_ST_FAULT_CONFIG) ? " fault_config" : "");
    for (m = 0; m < IJC_FMU_N_INPUT_COLS; ++m) {
        const ijc_fmu_incol_t *ic = &IJC_FMU_INPUT_COLS[m];
        double xv;
        if (ic->joint != j) continue;
        xv = (double)x[ic->col];
        if (!isfinite(xv) || fabs(xv) > (double)cfg->input_max)
            c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Warning, "logFault",
                         "joint %d: input %s = %g is %s (input_max = %g)", (int)j + 1, ic->name, xv,
                         isfinite(xv) ? "beyond input_max" : "not finite", (double)cfg->input_max);
    }
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    const double T = IJC_FMU_T;
    double q, nd;
    uint64_t n, i;
    size_t j;
    fmi2Status ret = fmi2OK;
    (void)noSetPrior;
    if (!c) return fmi2Error;
    if (c->state != ST_STEP) return refuse(c, "fmi2DoStep", "call fmi2ExitInitializationMode first");
    q = h / T;
    nd = floor(q + 0.5);
    if (!(isfinite(h) && h > 0.0 && nd >= 1.0 && nd < 4.0e15 && fabs(h - nd * T) <= IJC_FMU_STEP_RTOL * h)) {
        if (c->cb.logger)
            c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError",
                         "fmi2DoStep: communication step h = %.17g s is not a whole multiple of the control period "
                         "T = %.17g s (h/T = %.17g): the servo runs whole periods only; nothing was done",
                         h, T, q);
        return fmi2Error;
    }
    (void)t;
    n = (uint64_t)nd;
    memset(c->st, 0, sizeof c->st);
    for (i = 0; i < n; ++i) {
        ijc_servo_step_batch(c->servo, IJC_FMU_N_JOINTS, c->in, c->out, c->st1);
        for (j = 0; j < IJC_FMU_N_JOINTS; ++j) c->st[j] |= c->st1[j];
    }
    c->k += n;
    for (j = 0; j < IJC_FMU_N_JOINTS; ++j) {
        if ((c->st[j] & IJC_ST_FAULT) && !(c->fault[j] & IJC_ST_FAULT)) {
            report_fault(c, j, c->t0 + (double)(c->k - n) * T);
            ret = fmi2Warning;
        }
        c->fault[j] |= c->st[j] & IJC_ST_FAULT_ANY;
    }
    logf_(c, fmi2OK, "logAll", "fmi2DoStep: %.0f period(s) of T = %g s done, now t = %.9g s", nd, T,
          c->t0 + (double)c->k * T);
    return ret;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    if (!c || !value) return fmi2Error;
    if (s == fmi2DoStepStatus) { *value = fmi2OK; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    ijc_fmu_t *c = (ijc_fmu_t *)comp;
    if (!c || !value) return fmi2Error;
    if (s == fmi2LastSuccessfulTime) { *value = c->t0 + (double)c->k * IJC_FMU_T; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{ (void)c; (void)s; (void)value; return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (!c || !value) return fmi2Error;
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{ (void)c; (void)s; (void)value; return fmi2Discard; }
