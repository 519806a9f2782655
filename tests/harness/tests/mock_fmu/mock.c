/*
 * A tiny FMI 2.0 Co-Simulation FMU used to test the fmi-harness importer.
 * Written for these tests; the types below restate the FMI 2.0 "default"
 * platform ABI.
 *
 * Model: dx/dt = -k*x + u(t),  y = 2*u + x,  x(0) = x0
 *   Real    vr0 u (input), vr1 x (output), vr2 k (parameter), vr3 y (output),
 *           vr4 time (output), vr5 x0 (parameter)
 *   Integer vr0 steps (output), vr1 mode (parameter)
 *   Boolean vr0 flag (parameter), vr1 flag_out (output)
 *   String  vr0 label (parameter), vr1 resourceLocation (local)
 * Inputs can be interpolated (order-1 derivative of u); DoStep returns
 * fmi2Discard if |u| > 1e6. Built with -DOMIT_CANCEL_STEP it lacks
 * fmi2CancelStep (for the missing-symbol test).
 */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#ifdef _WIN32
#define EXPORT __declspec(dllexport)
#else
#define EXPORT __attribute__((visibility("default")))
#endif
#define GUID "{5a1f3c1e-mock-4d2b-9c3a-harness00001}"

typedef struct {
    double time, u, du, x, k, x0;
    int steps, mode, flag;
    char label[2048];
} State;

enum { INSTANTIATED, INITIALIZATION, STEP_COMPLETE, TERMINATED };

typedef struct {
    State s;
    int phase;
    int logging;
    char name[128];
    char resource[1024];
    const fmi2CallbackFunctions *cb;
} Inst;

#define LOG(inst, status, cat, ...)                                                   \
    (inst)->cb->logger((inst)->cb->componentEnvironment, (inst)->name, status, cat, \
                       __VA_ARGS__)

static void defaults(Inst *m) {
    memset(&m->s, 0, sizeof m->s);
    m->s.k = 1.0;
    m->s.mode = 1;
    strcpy(m->s.label, "mock");
    m->phase = INSTANTIATED;
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resource, const fmi2CallbackFunctions *cb,
                                     fmi2Boolean visible, fmi2Boolean loggingOn) {
    Inst *m;
    (void)visible;
    if (cb == NULL || cb->logger == NULL || cb->allocateMemory == NULL) return NULL;
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "wrong GUID %s (expected %s) or type %d", guid ? guid : "(null)", GUID,
                   (int)type);
        return NULL;
    }
    m = (Inst *)cb->allocateMemory(1, sizeof(Inst));
    if (m == NULL) return NULL;
    m->cb = cb;
    m->logging = loggingOn;
    snprintf(m->name, sizeof m->name, "%s", name ? name : "");
    snprintf(m->resource, sizeof m->resource, "%s", resource ? resource : "");
    defaults(m);
    if (m->logging)
        LOG(m, fmi2OK, "logAll", "instantiated %s, resources at %s, %d%% done, pi=%.3f", m->name,
            m->resource, 100, 3.14159);
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Inst *m = (Inst *)c;
    if (m) m->cb->freeMemory(m);
}

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String cats[]) {
    Inst *m = (Inst *)c;
    size_t i;
    m->logging = on;
    for (i = 0; i < n; i++) LOG(m, fmi2OK, "logAll", "category %s enabled", cats[i]);
    LOG(m, fmi2OK, "logAll", "debug logging %s with %u categories", on ? "on" : "off",
        (unsigned)n);
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop) {
    Inst *m = (Inst *)c;
    if (m->phase != INSTANTIATED) return fmi2Error;
    m->s.time = start;
    if (m->logging)
        LOG(m, fmi2OK, "logAll", "setup tol=%d:%g start=%g stop=%d:%g", tolDefined, tol, start,
            stopDefined, stop);
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Inst *m = (Inst *)c;
    if (m->phase != INSTANTIATED) return fmi2Error;
    m->phase = INITIALIZATION;
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Inst *m = (Inst *)c;
    if (m->phase != INITIALIZATION) return fmi2Error;
    m->s.x = m->s.x0;
    m->phase = STEP_COMPLETE;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Inst *m = (Inst *)c;
    if (m->phase != STEP_COMPLETE) return fmi2Error;
    m->phase = TERMINATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    defaults((Inst *)c);
    return fmi2OK;
}

static double y_of(const State *s) { return 2.0 * s->u + s->x; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              fmi2Real v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
        case 0: v[i] = m->s.u; break;
        case 1: v[i] = m->phase == INITIALIZATION ? m->s.x0 : m->s.x; break;
        case 2: v[i] = m->s.k; break;
        case 3: v[i] = y_of(&m->s); break;
        case 4: v[i] = m->s.time; break;
        case 5: v[i] = m->s.x0; break;
        default: LOG(m, fmi2Error, "logStatusError", "GetReal: bad vr %u", vr[i]); return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              const fmi2Real v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
        case 0: m->s.u = v[i]; m->s.du = 0.0; break;
        case 2:
        case 5:
            if (m->phase != INSTANTIATED && m->phase != INITIALIZATION) {
                LOG(m, fmi2Error, "logStatusError", "parameter vr %u is fixed", vr[i]);
                return fmi2Error;
            }
            if (vr[i] == 2) m->s.k = v[i]; else m->s.x0 = v[i];
            break;
        default:
            LOG(m, fmi2Error, "logStatusError", "SetReal: vr %u is not settable", vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Integer v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = m->s.steps;
        else if (vr[i] == 1) v[i] = m->s.mode;
        else return fmi2Error;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Integer v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 1) m->s.mode = v[i];
        else return fmi2Error;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Boolean v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 0 || vr[i] == 1) v[i] = m->s.flag;
        else return fmi2Error;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Boolean v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 0) m->s.flag = v[i] != 0;
        else return fmi2Error;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                fmi2String v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = m->s.label;
        else if (vr[i] == 1) v[i] = m->resource;
        else return fmi2Error;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                const fmi2String v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != 0) return fmi2Error;
        snprintf(m->s.label, sizeof m->s.label, "%s", v[i]);
        LOG(m, fmi2OK, "logAll", "label set to <%s> (%u chars)", m->s.label,
            (unsigned)strlen(m->s.label));
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Inst *m = (Inst *)c;
    if (*state == NULL) *state = m->cb->allocateMemory(1, sizeof(State));
    if (*state == NULL) return fmi2Error;
    memcpy(*state, &m->s, sizeof(State));
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    Inst *m = (Inst *)c;
    if (state == NULL) return fmi2Error;
    memcpy(&m->s, state, sizeof(State));
    return fmi2OK;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Inst *m = (Inst *)c;
    if (state == NULL) return fmi2OK;
    m->cb->freeMemory(*state);
    *state = NULL;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)c;
    (void)state;
    *size = sizeof(State);
    return fmi2OK;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte buf[],
                                        size_t size) {
    (void)c;
    if (size != sizeof(State)) return fmi2Error;
    memcpy(buf, state, size);
    return fmi2OK;
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte buf[], size_t size,
                                          fmi2FMUstate *state) {
    Inst *m = (Inst *)c;
    if (size != sizeof(State)) {
        LOG(m, fmi2Error, "logStatusError", "bad serialized size %u", (unsigned)size);
        return fmi2Error;
    }
    if (*state == NULL) *state = m->cb->allocateMemory(1, sizeof(State));
    if (*state == NULL) return fmi2Error;
    memcpy(*state, buf, size);
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unk[],
                                               size_t nu, const fmi2ValueReference kn[],
                                               size_t nk, const fmi2Real dk[], fmi2Real du[]) {
    size_t i, j;
    (void)c;
    for (i = 0; i < nu; i++) {
        du[i] = 0.0;
        for (j = 0; j < nk; j++) {
            double jac = 0.0;
            if (unk[i] == 3 && kn[j] == 0) jac = 2.0; /* dy/du */
            if (unk[i] == 3 && kn[j] == 1) jac = 1.0; /* dy/dx */
            if (unk[i] == 1 && kn[j] == 1) jac = 1.0;
            du[i] += jac * dk[j];
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t n, const fmi2Integer order[],
                                              const fmi2Real v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != 0 || order[i] != 1) return fmi2Error;
        m->s.du = v[i];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                               size_t n, const fmi2Integer order[],
                                               fmi2Real v[]) {
    Inst *m = (Inst *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != 1 || order[i] != 1) return fmi2Error;
        v[i] = -m->s.k * m->s.x + m->s.u;
    }
    return fmi2OK;
}

static double rhs(const State *s, double x, double tau) {
    return -s->k * x + s->u + s->du * tau;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Inst *m = (Inst *)c;
    State *s = &m->s;
    int i, nsub = 50;
    double dt, tau = 0.0, x;
    (void)noSetPrior;
    if (m->phase != STEP_COMPLETE) {
        LOG(m, fmi2Error, "logStatusError", "fmi2DoStep called in state %d", m->phase);
        return fmi2Error;
    }
    if (!(h > 0.0) || t - s->time > 1e-9 || s->time - t > 1e-9) {
        LOG(m, fmi2Error, "logStatusError", "bad step t=%.17g h=%g (time %.17g)", t, h, s->time);
        return fmi2Error;
    }
    if (s->u > 1e6 || s->u < -1e6) {
        LOG(m, fmi2Warning, "logStatusWarning", "input %g too large, step discarded", s->u);
        return fmi2Discard;
    }
    /* classic RK4 on tau in [0, h] */
    dt = h / nsub;
    x = s->x;
    for (i = 0; i < nsub; i++) {
        double k1 = rhs(s, x, tau);
        double k2 = rhs(s, x + 0.5 * dt * k1, tau + 0.5 * dt);
        double k3 = rhs(s, x + 0.5 * dt * k2, tau + 0.5 * dt);
        double k4 = rhs(s, x + dt * k3, tau + dt);
        x += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
        tau += dt;
    }
    s->x = x;
    /* the input continues along its derivative until set again */
    s->u += s->du * h;
    s->time = t + h;
    s->steps++;
    return fmi2OK;
}

#ifndef OMIT_CANCEL_STEP
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    (void)c;
    return fmi2Error;
}
#endif

EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)c;
    if (k != fmi2DoStepStatus) return fmi2Discard;
    *v = fmi2OK;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Inst *m = (Inst *)c;
    if (k != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = m->s.time;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)c;
    (void)k;
    (void)v;
    return fmi2Discard;
}

EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    Inst *m = (Inst *)c;
    if (k != fmi2Terminated) return fmi2Discard;
    *v = m->phase == TERMINATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)c;
    (void)k;
    (void)v;
    return fmi2Discard;
}
