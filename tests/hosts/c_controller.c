/*
 * CController: FeedbackController's law written in C, a foreign FMU for the tests only.
 *
 * Same connectors as FeedbackController (inputs wheel.z/v/a, body.z/v/a; output current;
 * the six gain parameters), plain FMI 2.0 co-simulation without the derivative interface
 * (canInterpolateInputs is false: fmi2SetRealInputDerivatives and
 * fmi2GetRealOutputDerivatives return fmi2Error). The law is evaluated in the same order of
 * operations as controller/feedback_controller.py, per unit of G_nom:
 *
 *     i = -C6/G z1 + C3/G v1 + C2/G a1 + C6/G z2 + C5/G v2 + C4/G a2
 *
 * Value references: 0-5 inputs, 6 current, 7-12 the gains C2, C3, C4, C5, C6, G_nom.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum { WHEEL_Z, WHEEL_V, WHEEL_A, BODY_Z, BODY_V, BODY_A, CURRENT, C2, C3, C4, C5, C6, G_NOM, COUNT };

typedef struct {
    fmi2Real values[COUNT];
    fmi2CallbackFunctions callbacks;
    char name[128];
} Controller;

static const fmi2Real defaults[COUNT] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 360 * 4448.22162};

static fmi2Real current(const fmi2Real *v) {
    fmi2Real g = v[G_NOM];
    fmi2Real k1 = -v[C6] / g, k2 = v[C3] / g, k3 = v[C2] / g, k4 = v[C6] / g, k5 = v[C5] / g, k6 = v[C4] / g;
    return k1 * v[WHEEL_Z] + k2 * v[WHEEL_V] + k3 * v[WHEEL_A] + k4 * v[BODY_Z] + k5 * v[BODY_V] + k6 * v[BODY_A];
}

static fmi2Status refuse(fmi2Component c, const char *what) {
    Controller *self = c;
    if (self->callbacks.logger)
        self->callbacks.logger(self->callbacks.componentEnvironment, self->name, fmi2Error, "logStatusError",
                               what);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    (void)guid; (void)resources; (void)visible; (void)logging;
    if (type != fmi2CoSimulation) return NULL;
    Controller *self = calloc(1, sizeof *self);
    if (!self) return NULL;
    memcpy(self->values, defaults, sizeof defaults);
    if (callbacks) self->callbacks = *callbacks;
    strncpy(self->name, name ? name : "", sizeof self->name - 1);
    return self;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real start,
                               fmi2Boolean stopDefined, fmi2Real stop) {
    (void)c; (void)toleranceDefined; (void)tolerance; (void)start; (void)stopDefined; (void)stop;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    memcpy(((Controller *)c)->values, defaults, sizeof defaults);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Controller *self = c;
    self->values[CURRENT] = current(self->values);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= COUNT) return refuse(c, "fmi2GetReal: unknown value reference");
        value[i] = self->values[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Controller *self = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= COUNT || vr[i] == CURRENT) return refuse(c, "fmi2SetReal: not an input or parameter");
        self->values[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)c; (void)t; (void)h; (void)noSetFMUStatePriorToCurrentPoint;
    return fmi2OK;  /* a static law: nothing to integrate */
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return refuse(c, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return refuse(c, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder is 0)");
}

/* Not supported: the rest of the FMI 2.0 co-simulation interface. */
#define UNSUPPORTED(signature) signature { return refuse(c, "not supported"); }
UNSUPPORTED(fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]))
UNSUPPORTED(fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]))
UNSUPPORTED(fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]))
UNSUPPORTED(fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]))
UNSUPPORTED(fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]))
UNSUPPORTED(fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]))
UNSUPPORTED(fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s))
UNSUPPORTED(fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s))
UNSUPPORTED(fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s))
UNSUPPORTED(fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size))
UNSUPPORTED(fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size))
UNSUPPORTED(fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s))
UNSUPPORTED(fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                                    const fmi2ValueReference k[], size_t nk, const fmi2Real dk[],
                                                    fmi2Real du[]))
UNSUPPORTED(fmi2Status fmi2CancelStep(fmi2Component c))
UNSUPPORTED(fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v))
UNSUPPORTED(fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v))
UNSUPPORTED(fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v))
UNSUPPORTED(fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v))
UNSUPPORTED(fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v))
