/*
 * FMI 2.0's co-simulation state machine, for every FMU the project ships: the front library of the
 * component FMUs (front.c) and the system FMU (cosim/export/system_fmu.c).
 *
 * The states are those of FMI 2.0 §4.2.4 that a synchronous slave can be in (stepInProgress and
 * stepCanceled need asynchronous steps, which no FMU here has), and each function has the mask of
 * the states in which the standard's table of calling sequences allows it. A call in any other
 * state is answered fmi2Error, with a log line that names the call and the state, and moves the
 * instance to the error state (as the Reference FMUs do); after fmi2Fatal only fmi2FreeInstance
 * is served. fmi2FreeInstance is taken in every state: a host that frees must never be crashed.
 */
#ifndef SUSPENSION_FMI2_STATES_H
#define SUSPENSION_FMI2_STATES_H

#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

enum {
    STATE_INSTANTIATED = 1 << 0,
    STATE_INITIALIZATION_MODE = 1 << 1,
    STATE_STEP_COMPLETE = 1 << 2,
    STATE_STEP_FAILED = 1 << 3, /* fmi2DoStep returned fmi2Discard */
    STATE_TERMINATED = 1 << 4,
    STATE_ERROR = 1 << 5,       /* a call returned fmi2Error */
    STATE_FATAL = 1 << 6,       /* a call returned fmi2Fatal */
};

#define STATES_ALIVE (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE | STATE_STEP_FAILED | \
                      STATE_TERMINATED | STATE_ERROR)
#define STATES_READABLE (STATES_ALIVE & ~STATE_INSTANTIATED)

#define MASK_fmi2SetDebugLogging STATES_ALIVE
#define MASK_fmi2SetupExperiment STATE_INSTANTIATED
#define MASK_fmi2EnterInitializationMode STATE_INSTANTIATED
#define MASK_fmi2ExitInitializationMode STATE_INITIALIZATION_MODE
#define MASK_fmi2Terminate (STATE_STEP_COMPLETE | STATE_STEP_FAILED)
#define MASK_fmi2Reset STATES_ALIVE
#define MASK_fmi2GetReal STATES_READABLE
#define MASK_fmi2GetInteger STATES_READABLE
#define MASK_fmi2GetBoolean STATES_READABLE
#define MASK_fmi2GetString STATES_READABLE
#define MASK_fmi2SetReal (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE)
#define MASK_fmi2SetInteger MASK_fmi2SetReal
#define MASK_fmi2SetBoolean MASK_fmi2SetReal
#define MASK_fmi2SetString MASK_fmi2SetReal
#define MASK_fmi2GetFMUstate STATES_ALIVE
#define MASK_fmi2SetFMUstate STATES_ALIVE
#define MASK_fmi2FreeFMUstate STATES_ALIVE
#define MASK_fmi2SerializedFMUstateSize STATES_ALIVE
#define MASK_fmi2SerializeFMUstate STATES_ALIVE
#define MASK_fmi2DeSerializeFMUstate STATES_ALIVE
#define MASK_fmi2GetDirectionalDerivative STATES_READABLE
#define MASK_fmi2SetRealInputDerivatives (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE)
#define MASK_fmi2GetRealOutputDerivatives (STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED | STATE_ERROR)
#define MASK_fmi2DoStep STATE_STEP_COMPLETE
#define MASK_fmi2CancelStep 0 /* stepInProgress only: never, for a synchronous slave */
#define MASK_fmi2GetStatus (STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED)
#define MASK_fmi2GetRealStatus MASK_fmi2GetStatus
#define MASK_fmi2GetIntegerStatus MASK_fmi2GetStatus
#define MASK_fmi2GetBooleanStatus MASK_fmi2GetStatus
#define MASK_fmi2GetStringStatus MASK_fmi2GetStatus

static inline const char *state_name(int state) {
    switch (state) {
        case STATE_INSTANTIATED: return "instantiated";
        case STATE_INITIALIZATION_MODE: return "initialization mode";
        case STATE_STEP_COMPLETE: return "step complete";
        case STATE_STEP_FAILED: return "step failed";
        case STATE_TERMINATED: return "terminated";
        case STATE_ERROR: return "error";
        case STATE_FATAL: return "fatal";
        default: return "unknown";
    }
}

/* The message for `function` called in `state`, which `mask` does not allow: the states it may be
   called in, named. */
static inline void illegal_call_text(char *text, size_t size, const char *function, int state, int mask) {
    size_t used = (size_t)snprintf(text, size, "%s: illegal call sequence: the instance is in state %s; FMI 2.0 "
                                   "allows %s in ", function, state_name(state), function);
    const char *separator = "";
    if (!mask && used < size) used += (size_t)snprintf(text + used, size - used, "no state of a synchronous slave");
    for (int bit = STATE_INSTANTIATED; bit <= STATE_FATAL && used < size; bit <<= 1)
        if (mask & bit) {
            used += (size_t)snprintf(text + used, size - used, "%s%s", separator, state_name(bit));
            separator = ", ";
        }
    if (used < size) snprintf(text + used, size - used, "%s", state == STATE_FATAL ? "; after fmi2Fatal the instance "
                              "can only be freed" : "");
}

/* The state after a call that returned `status` in `state` (leaving the state the call itself set
   when it succeeded): fmi2Error leads to the error state, fmi2Fatal to the fatal one, which no
   later call leaves. */
static inline int state_after(int state, fmi2Status status) {
    if (state == STATE_FATAL || status == fmi2Fatal) return STATE_FATAL;
    if (status == fmi2Error) return STATE_ERROR;
    return state;
}

#endif
