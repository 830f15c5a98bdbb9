/*
 * A call-sequence fuzzer of FMI 2.0 co-simulation FMUs, for the tests: seeded random sequences of
 * FMI calls, legal and illegal, on one FMU, each status checked against FMI 2.0's state machine
 * as this file writes it from the standard's table of calling sequences (§4.2.4) - its own,
 * independent of the FMUs under test. Built with -fsanitize=address,undefined by the tests.
 *
 *     fmi_fuzz PLAN SEED COUNT [INDEX]
 *
 * runs COUNT sequences (only sequence INDEX with a fourth argument: the replay of one), each
 * fmi2Instantiate, 1 to 16 calls drawn at random, fmi2FreeInstance. PLAN, a directive a line:
 *
 *     fmu FOLDER IDENTIFIER GUID    the FMU, unpacked in FOLDER
 *     parameter VR VALUE            a Real parameter and a value it takes (set before initialization ends)
 *     input VR                      a Real input (fmi2SetReal with a small value)
 *     input-derivative VR           an input that takes fmi2SetRealInputDerivatives of order 1
 *     output VR                     a Real output (fmi2GetReal)
 *     output-derivative VR          an output with fmi2GetRealOutputDerivatives of order 1
 *     states 0|1                    whether fmi2GetFMUstate and fmi2SetFMUstate are supported
 *     step H                        the communication step
 *
 * A call that FMI 2.0 does not allow in the state the instance is in must answer fmi2Error and
 * log a message naming it as an illegal call sequence; the instance is then in the error state.
 * An allowed call must answer fmi2OK (or fmi2Warning), but a call with a NULL array, which must
 * answer fmi2Error; in the error state, where FMI 2.0 allows the getters for diagnostics only, an
 * allowed call may answer fmi2Error too (fmi2Reset must succeed). At the end it prints each call's count of every status, and for the first
 * sequence that broke the rules the whole sequence, for its replay; it exits 1 then, else 0.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

enum { INSTANTIATED = 1, INITIALIZATION = 2, STEP_COMPLETE = 4, STEP_FAILED = 8, TERMINATED = 16, ERROR = 32 };
#define ALIVE (INSTANTIATED | INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR)
#define READABLE (INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR)
#define SETTABLE (INSTANTIATED | INITIALIZATION | STEP_COMPLETE)
#define STATUS_STATES (STEP_COMPLETE | STEP_FAILED | TERMINATED)

static const char *state_names[] = {"instantiated", "initialization mode", "step complete", "step failed",
                                    "terminated", "error"};

static const char *state_name(int state) {
    for (int i = 0; i < 6; i++)
        if (state == 1 << i) return state_names[i];
    return "?";
}

/* The calls drawn, with the states FMI 2.0 allows each in (the standard's table). */
typedef enum {
    SETUP, ENTER, EXIT, SET_PARAMETER, SET_INPUT, GET_OUTPUT, SET_DERIVATIVE, GET_DERIVATIVE, DO_STEP, TERMINATE,
    RESET, REAL_STATUS, BOOLEAN_STATUS, CANCEL, DEBUG_LOGGING, FMU_STATE, NULL_ARRAY, CALLS
} Kind;

static const struct { const char *name, *function; int allowed; } CALL[CALLS] = {
    {"setup", "fmi2SetupExperiment", INSTANTIATED},
    {"enter", "fmi2EnterInitializationMode", INSTANTIATED},
    {"exit", "fmi2ExitInitializationMode", INITIALIZATION},
    {"set-parameter", "fmi2SetReal", INSTANTIATED | INITIALIZATION},  /* drawn only outside step complete */
    {"set-input", "fmi2SetReal", SETTABLE},
    {"get-output", "fmi2GetReal", READABLE},
    {"set-derivative", "fmi2SetRealInputDerivatives", SETTABLE},
    {"get-derivative", "fmi2GetRealOutputDerivatives", STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR},
    {"step", "fmi2DoStep", STEP_COMPLETE},
    {"terminate", "fmi2Terminate", STEP_COMPLETE | STEP_FAILED},
    {"reset", "fmi2Reset", ALIVE},
    {"real-status", "fmi2GetRealStatus", STATUS_STATES},
    {"boolean-status", "fmi2GetBooleanStatus", STATUS_STATES},
    {"cancel", "fmi2CancelStep", 0},  /* stepInProgress only: never for a synchronous step */
    {"debug-logging", "fmi2SetDebugLogging", ALIVE},
    {"fmu-state", "fmi2GetFMUstate", ALIVE},
    {"null-array", "fmi2GetReal", READABLE},
};

static struct {
    void *library;
    char folder[4096], identifier[256], guid[256];
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *getReal;
    fmi2SetRealTYPE *setReal;
    fmi2SetRealInputDerivativesTYPE *setRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *getRealOutputDerivatives;
    fmi2DoStepTYPE *doStep;
    fmi2CancelStepTYPE *cancelStep;
    fmi2GetRealStatusTYPE *getRealStatus;
    fmi2GetBooleanStatusTYPE *getBooleanStatus;
    fmi2SetDebugLoggingTYPE *setDebugLogging;
    fmi2GetFMUstateTYPE *getFMUstate;
    fmi2SetFMUstateTYPE *setFMUstate;
    fmi2FreeFMUstateTYPE *freeFMUstate;
} fmu;

#define MAX 64
static fmi2ValueReference parameters[MAX], inputs[MAX], input_derivatives[MAX], outputs[MAX], output_derivatives[MAX];
static double parameter_values[MAX];
static int parameter_count, input_count, input_derivative_count, output_count, output_derivative_count, has_states;
static double step = 1e-3;
static long counts[CALLS][5];
static char last_message[8192];
static int illegal_logged;

static void logger(fmi2ComponentEnvironment environment, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)environment; (void)instance; (void)status; (void)category;
    va_list arguments;
    va_start(arguments, message);
    vsnprintf(last_message, sizeof last_message, message ? message : "", arguments);
    va_end(arguments);
    if (strstr(last_message, "illegal call sequence")) illegal_logged = 1;
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static uint64_t random_state;
static uint64_t next_random(void) { /* xorshift64* */
    random_state ^= random_state >> 12;
    random_state ^= random_state << 25;
    random_state ^= random_state >> 27;
    return random_state * 2685821657736338717ULL;
}
static int draw(int n) { return (int)(next_random() % (uint64_t)n); }

#define SYMBOL(member, name) if (!(fmu.member = dlsym(fmu.library, name))) { fprintf(stderr, "no %s\n", name); return -1; }

static int load(void) {
    char binary[4400];
    snprintf(binary, sizeof binary, "%s/binaries/linux64/%s.so", fmu.folder, fmu.identifier);
    if (!(fmu.library = dlopen(binary, RTLD_NOW | RTLD_LOCAL))) {
        fprintf(stderr, "cannot load %s: %s\n", binary, dlerror());
        return -1;
    }
    SYMBOL(instantiate, "fmi2Instantiate") SYMBOL(freeInstance, "fmi2FreeInstance")
    SYMBOL(setupExperiment, "fmi2SetupExperiment") SYMBOL(enterInitializationMode, "fmi2EnterInitializationMode")
    SYMBOL(exitInitializationMode, "fmi2ExitInitializationMode") SYMBOL(terminate, "fmi2Terminate")
    SYMBOL(reset, "fmi2Reset") SYMBOL(getReal, "fmi2GetReal") SYMBOL(setReal, "fmi2SetReal")
    SYMBOL(setRealInputDerivatives, "fmi2SetRealInputDerivatives")
    SYMBOL(getRealOutputDerivatives, "fmi2GetRealOutputDerivatives") SYMBOL(doStep, "fmi2DoStep")
    SYMBOL(cancelStep, "fmi2CancelStep") SYMBOL(getRealStatus, "fmi2GetRealStatus")
    SYMBOL(getBooleanStatus, "fmi2GetBooleanStatus") SYMBOL(setDebugLogging, "fmi2SetDebugLogging")
    SYMBOL(getFMUstate, "fmi2GetFMUstate") SYMBOL(setFMUstate, "fmi2SetFMUstate")
    SYMBOL(freeFMUstate, "fmi2FreeFMUstate")
    return 0;
}

static int read_plan(const char *path) {
    FILE *file = fopen(path, "r");
    if (!file) return -1;
    char line[8192];
    while (fgets(line, sizeof line, file)) {
        unsigned vr;
        double value;
        if (sscanf(line, "fmu %4095s %255s %255s", fmu.folder, fmu.identifier, fmu.guid) == 3) continue;
        if (sscanf(line, "parameter %u %lf", &vr, &value) == 2 && parameter_count < MAX) {
            parameter_values[parameter_count] = value;
            parameters[parameter_count++] = vr;
        } else if (sscanf(line, "input-derivative %u", &vr) == 1 && input_derivative_count < MAX)
            input_derivatives[input_derivative_count++] = vr;
        else if (sscanf(line, "output-derivative %u", &vr) == 1 && output_derivative_count < MAX)
            output_derivatives[output_derivative_count++] = vr;
        else if (sscanf(line, "input %u", &vr) == 1 && input_count < MAX) inputs[input_count++] = vr;
        else if (sscanf(line, "output %u", &vr) == 1 && output_count < MAX) outputs[output_count++] = vr;
        else if (sscanf(line, "states %d", &has_states) == 1) continue;
        else if (sscanf(line, "step %lf", &step) == 1) continue;
    }
    fclose(file);
    return fmu.folder[0] ? 0 : -1;
}

/* The calls that can be drawn in `state` for this FMU (a parameter is not set in step complete,
   where FMI 2.0 leaves a fixed parameter's set to the FMU). */
static int drawable(Kind kind, int state) {
    switch (kind) {
        case SET_PARAMETER: return parameter_count && state != STEP_COMPLETE;
        case SET_INPUT: return input_count > 0;
        case GET_OUTPUT: case NULL_ARRAY: return output_count > 0;
        case SET_DERIVATIVE: return input_derivative_count > 0;
        case GET_DERIVATIVE: return output_derivative_count > 0;
        case FMU_STATE: return has_states;
        default: return 1;
    }
}

/* Draw a call, favouring those that move the instance on, so that later states are reached. */
static Kind draw_call(int state) {
    for (;;) {
        Kind kind;
        int favour = draw(2);
        if (favour == 0 && state == INSTANTIATED) kind = draw(2) ? ENTER : SETUP;
        else if (favour == 0 && state == INITIALIZATION) kind = EXIT;
        else if (favour == 0 && state == STEP_COMPLETE) kind = DO_STEP;
        else kind = (Kind)draw(CALLS);
        if (drawable(kind, state)) return kind;
    }
}

typedef struct {
    fmi2Component c;
    double time;
} Instance;

/* The call `kind` on the instance; its status. */
static fmi2Status call(Instance *instance, Kind kind) {
    fmi2Component c = instance->c;
    double value = 0.001 * draw(100), values[MAX];
    fmi2Integer orders[MAX];
    for (int i = 0; i < MAX; i++) orders[i] = 1;
    switch (kind) {
        case SETUP: return fmu.setupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        case ENTER: return fmu.enterInitializationMode(c);
        case EXIT: return fmu.exitInitializationMode(c);
        case SET_PARAMETER: {
            int i = draw(parameter_count);
            return fmu.setReal(c, &parameters[i], 1, &parameter_values[i]);
        }
        case SET_INPUT: return fmu.setReal(c, &inputs[draw(input_count)], 1, &value);
        case GET_OUTPUT: return fmu.getReal(c, outputs, (size_t)output_count, values);
        case SET_DERIVATIVE: return fmu.setRealInputDerivatives(c, &input_derivatives[draw(input_derivative_count)], 1,
                                                                orders, &value);
        case GET_DERIVATIVE: return fmu.getRealOutputDerivatives(c, output_derivatives, (size_t)output_derivative_count,
                                                                 orders, values);
        case DO_STEP: {
            fmi2Status status = fmu.doStep(c, instance->time, step, fmi2True);
            if (status <= fmi2Warning) instance->time += step;
            return status;
        }
        case TERMINATE: return fmu.terminate(c);
        case RESET: {
            fmi2Status status = fmu.reset(c);
            if (status <= fmi2Warning) instance->time = 0.0;
            return status;
        }
        case REAL_STATUS: { fmi2Real t; return fmu.getRealStatus(c, fmi2LastSuccessfulTime, &t); }
        case BOOLEAN_STATUS: { fmi2Boolean done; return fmu.getBooleanStatus(c, fmi2Terminated, &done); }
        case CANCEL: return fmu.cancelStep(c);
        case DEBUG_LOGGING: return fmu.setDebugLogging(c, fmi2True, 0, NULL);
        case FMU_STATE: {  /* saved, restored and freed: the instance as it was */
            fmi2FMUstate saved = NULL;
            fmi2Status status = fmu.getFMUstate(c, &saved);
            if (status > fmi2Warning) return status;
            fmi2Status restored = fmu.setFMUstate(c, saved), freed = fmu.freeFMUstate(c, &saved);
            return restored > freed ? restored : freed;
        }
        case NULL_ARRAY: return fmu.getReal(c, outputs, (size_t)output_count, NULL);
        default: return fmi2Fatal;
    }
}

/* The state FMI 2.0 leaves after an allowed call that succeeded. */
static int after(Kind kind, int state) {
    switch (kind) {
        case ENTER: return INITIALIZATION;
        case EXIT: return STEP_COMPLETE;
        case TERMINATE: return TERMINATED;
        case RESET: return INSTANTIATED;
        default: return state;
    }
}

static const char *status_names[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"};

/* Sequence `index` of `seed`; 0 if every status was the state machine's, else 1 with it printed. */
static int sequence(uint64_t seed, long index, int print) {
    random_state = seed * 0x9E3779B97F4A7C15ULL + (uint64_t)index + 1;
    for (int i = 0; i < 8; i++) next_random();
    char location[4200];
    snprintf(location, sizeof location, "file://%s/resources", fmu.folder);
    Instance instance = {fmu.instantiate("fuzzed", fmi2CoSimulation, fmu.guid, location, &callbacks, fmi2False,
                                         fmi2True), 0.0};
    if (!instance.c) {
        fprintf(stderr, "sequence %ld: fmi2Instantiate failed: %s\n", index, last_message);
        return 1;
    }
    int state = INSTANTIATED, length = 1 + draw(16), broken = 0;
    Kind drawn[16];
    fmi2Status got[16];
    int expected_error[16], states[16];
    for (int i = 0; i < length && !broken; i++) {
        Kind kind = drawn[i] = draw_call(state);
        int legal = (CALL[kind].allowed & state) != 0;
        illegal_logged = 0;
        last_message[0] = '\0';
        fmi2Status status = got[i] = call(&instance, kind);
        states[i] = state;
        counts[kind][status < 5 ? status : 4]++;
        expected_error[i] = !legal || kind == NULL_ARRAY;
        if (expected_error[i]) {
            broken = status != fmi2Error || (!legal && !illegal_logged);
            state = ERROR;
        } else if (state == ERROR && kind != RESET) {  /* diagnostics only: an answer, or fmi2Error, never worse */
            broken = status > fmi2Error;
        } else {
            broken = status > fmi2Warning;
            state = after(kind, state);
        }
        if (broken) length = i + 1;
    }
    if (broken || print) {
        printf("%s: seed %llu, sequence %ld (replay: fmi_fuzz PLAN %llu 1 %ld):\n", broken ? "BROKEN" : "sequence",
               (unsigned long long)seed, index, (unsigned long long)seed, index);
        for (int i = 0; i < length; i++)
            printf("  %2d. %-15s in %-19s -> %s (expected %s)%s\n", i + 1, CALL[drawn[i]].name, state_name(states[i]),
                   status_names[got[i] < 6 ? got[i] : 5], expected_error[i] ? "fmi2Error" : "fmi2OK",
                   broken && i == length - 1 ? "   <- here" : "");
        if (broken) printf("  last message: %s\n", last_message);
    }
    fmu.freeInstance(instance.c);
    return broken;
}

int main(int argc, char **argv) {
    if (argc < 4 || read_plan(argv[1]) || load()) {
        fprintf(stderr, "usage: fmi_fuzz PLAN SEED COUNT [INDEX] (a readable plan with its fmu line)\n");
        return 2;
    }
    uint64_t seed = strtoull(argv[2], NULL, 10);
    long count = strtol(argv[3], NULL, 10), broken = 0, run = 0;
    if (argc > 4) return sequence(seed, strtol(argv[4], NULL, 10), 1);
    for (long index = 0; index < count && !broken; index++, run++) broken += sequence(seed, index, 0);
    printf("sequences %ld, broken %ld\n", run, broken);
    for (int k = 0; k < CALLS; k++)
        printf("call %s %ld %ld %ld %ld %ld\n", CALL[k].name, counts[k][0], counts[k][1], counts[k][2], counts[k][3],
               counts[k][4]);
    return broken ? 1 : 0;
}
