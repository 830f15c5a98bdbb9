/*
 * The binary of every FMU of the project: binaries/linux64/<model>.so, its FMI 2.0 functions.
 *
 * pythonfmu's export library (binaries/linux64/pythonfmu-export.so beside this one) runs the
 * FMU's Python model but does not link the Python runtime: it takes the Python C API from the
 * process. This front library makes the FMU load in any FMI 2.0 host, and answers every call as
 * FMI 2.0 asks:
 *
 * - A Python in the process (interpreter.c): the host's, the one a standalone FMU carries, or one
 *   found on the machine.
 * - FMI 2.0's state machine (fmi2_states.h): every function is checked against the states the
 *   standard allows it in; an illegal call is fmi2Error with a log line naming the call and the
 *   state, and never reaches pythonfmu (which has no state machine of its own). After fmi2Fatal
 *   only fmi2FreeInstance is served; after the export library's fmi2Fatal, pythonfmu has released
 *   the instance's Python objects, so fmi2FreeInstance frees the front's record only (freeing
 *   pythonfmu's again would crash the host). fmi2Reset makes a new Python slave: the instance is
 *   as newly instantiated. The FMU states of fmi2GetFMUstate carry the FMI state with the model's.
 * - Every other call is forwarded to the export library, except the two functions of the
 *   standard derivative interface, which pythonfmu does not implement:
 *   fmi2SetRealInputDerivatives and fmi2GetRealOutputDerivatives (orders 1 and 2) are
 *   fmi2SetReal and fmi2GetReal calls on the model's internal derivative variables, whose
 *   value references resources/derivatives.txt lists. One call of either, for any mix of
 *   variables and orders, is one call into Python.
 * - The calls of every communication step go straight to the model's Python (direct.c).
 *   Messages the model logged there are passed on through the export library.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_states.h"
#include "front.h"

#define EXPORT_LIBRARY "pythonfmu-export.so"
#define MAX_ORDER 2
#define NO_REFERENCE ((fmi2ValueReference)-1)

/* A variable with derivatives: its value reference, then those of orders 1..MAX_ORDER. */
typedef struct {
    fmi2ValueReference reference;
    fmi2ValueReference derivative[MAX_ORDER];
} Derivatives;

static struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *getReal;
    fmi2GetIntegerTYPE *getInteger;
    fmi2GetBooleanTYPE *getBoolean;
    fmi2GetStringTYPE *getString;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2GetFMUstateTYPE *getFMUstate;
    fmi2SetFMUstateTYPE *setFMUstate;
    fmi2FreeFMUstateTYPE *freeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *serializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *serializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *deSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *getDirectionalDerivative;
    fmi2DoStepTYPE *doStep;
    fmi2CancelStepTYPE *cancelStep;
    fmi2GetStatusTYPE *getStatus;
    fmi2GetRealStatusTYPE *getRealStatus;
    fmi2GetIntegerStatusTYPE *getIntegerStatus;
    fmi2GetBooleanStatusTYPE *getBooleanStatus;
    fmi2GetStringStatusTYPE *getStringStatus;
    void (*finalizePythonInterpreter)(void);
} api;

static pthread_mutex_t load_lock = PTHREAD_MUTEX_INITIALIZER;
static void *export_handle;
static int live_instances;

static char resources[PATH_MAX], binaries[PATH_MAX];  /* the FMU's folders */
static Derivatives *inputs, *outputs;
static size_t input_count, output_count;
static long *input_at, *output_at;  /* by value reference (below references): the table's entry, -1 none */
static size_t references;

/* -- small helpers ------------------------------------------------------------------------- */

void log_message(const Instance *self, fmi2Status status, const char *message) {
    if (!self || !self->logger) return;
    const char *category = status == fmi2Fatal ? "logStatusFatal" : "logStatusError";
    if (strchr(message, '%'))  /* the message is a format: a '%' in it goes as an argument */
        self->logger(self->environment, self->name, status, category, "%s", message);
    else  /* as it is, for a logger that does not format */
        self->logger(self->environment, self->name, status, category, message);
}

/* The log categories of pythonfmu's model descriptions; logAll stands for every one. */
static const char *const LOG_CATEGORIES[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                             "logStatusFatal", "logAll"};
enum { LOG_CATEGORY_COUNT = sizeof LOG_CATEGORIES / sizeof *LOG_CATEGORIES,
       EVERY_CATEGORY = (1u << LOG_CATEGORY_COUNT) - 1 };

static int category_index(const char *category) {
    for (int i = 0; category && i < LOG_CATEGORY_COUNT; i++)
        if (!strcmp(category, LOG_CATEGORIES[i])) return i;
    return -1;
}

/* pythonfmu's messages on their way to the host. The export library always logs (instantiated
   with loggingOn, its debug logging never turned off), so that the front sees every fmi2Fatal:
   the one with which pythonfmu reports a Python exception of its own calls tells the host's
   Ctrl-C apart, and that KeyboardInterrupt is given back to the host (give_back) when the call
   returns, never taken for the model's failure, whether or not the host logs. The front filters
   for the host: an error or fatal message always reaches it (as the front's own, and as the
   Reference FMUs log errors), any other only with debug logging on in its category (logAll, or a
   category pythonfmu does not declare, as logAll). The messages are plain text (pythonfmu
   passes its text as the format): one with a '%' goes as an argument. */
static void relay(fmi2ComponentEnvironment environment, fmi2String instance, fmi2Status status, fmi2String category,
                  fmi2String message, ...) {
    Instance *self = environment;
    const char *text = message ? message : "";
    if (status == fmi2Fatal && strstr(text, "KeyboardInterrupt") && python_is_the_hosts())
        self->host_exit = HOST_INTERRUPT;
    int index = category_index(category);
    unsigned bit = 1u << (index < 0 ? LOG_CATEGORY_COUNT - 1 : index);
    int wanted = status >= fmi2Error || (self->categories & bit);
    if (!self->logger || !wanted) return;
    if (strchr(text, '%')) self->logger(self->environment, instance, status, category, "%s", text);
    else self->logger(self->environment, instance, status, category, text);
}

/* The folders of this FMU, from the path of this library: binaries/linux64/<model>.so. */
static int locate(char *error, size_t size) {
    Dl_info info;
    char library[PATH_MAX];
    if (!dladdr((void *)&locate, &info) || !info.dli_fname || !realpath(info.dli_fname, library)) {
        snprintf(error, size, "cannot find the path of the FMU's binary");
        return -1;
    }
    for (int up = 0; up < 3; up++) {  /* <model>.so, linux64, binaries */
        char *slash = strrchr(library, '/');
        if (!slash) {
            snprintf(error, size, "the FMU's binary %s is not in binaries/linux64/", info.dli_fname);
            return -1;
        }
        *slash = '\0';
        if (up == 0) copy_text(binaries, sizeof binaries, library);
    }
    snprintf(resources, sizeof resources, "%s/resources", library);
    return 0;
}

/* -- the derivative variables -------------------------------------------------------------- */

/* resources/derivatives.txt: lines "input|output <vr> <vr of order 1> <vr of order 2>",
   "-" for an order the model does not provide; "#" starts a comment. */
static int read_derivatives(char *error, size_t size) {
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/derivatives.txt", resources);
    char *text = read_file(path);
    if (!text) {
        snprintf(error, size, "cannot read %s", path);
        return -1;
    }
    size_t lines = 1;
    for (const char *c = text; *c; c++) lines += *c == '\n';
    free(inputs);
    free(outputs);
    inputs = calloc(lines, sizeof *inputs);
    outputs = calloc(lines, sizeof *outputs);
    input_count = output_count = 0;
    int status = inputs && outputs ? 0 : -1;
    for (char *line = strtok(text, "\n"); line && status == 0; line = strtok(NULL, "\n")) {
        char kind[16], fields[MAX_ORDER + 1][32];
        if (line[0] == '#' || sscanf(line, "%15s %31s %31s %31s", kind, fields[0], fields[1], fields[2]) != 4)
            continue;
        Derivatives entry;
        entry.reference = (fmi2ValueReference)strtoul(fields[0], NULL, 10);
        for (int k = 0; k < MAX_ORDER; k++)
            entry.derivative[k] = strcmp(fields[k + 1], "-") ? (fmi2ValueReference)strtoul(fields[k + 1], NULL, 10)
                                                             : NO_REFERENCE;
        if (!strcmp(kind, "input")) inputs[input_count++] = entry;
        else if (!strcmp(kind, "output")) outputs[output_count++] = entry;
    }
    free(input_at);
    free(output_at);
    references = 1;
    for (size_t i = 0; i < input_count; i++) references = inputs[i].reference >= references ? inputs[i].reference + 1 : references;
    for (size_t i = 0; i < output_count; i++) references = outputs[i].reference >= references ? outputs[i].reference + 1 : references;
    input_at = malloc(references * sizeof *input_at);
    output_at = malloc(references * sizeof *output_at);
    if (!input_at || !output_at) status = -1;
    for (size_t r = 0; !status && r < references; r++) input_at[r] = output_at[r] = -1;
    for (size_t i = 0; !status && i < input_count; i++) input_at[inputs[i].reference] = (long)i;
    for (size_t i = 0; !status && i < output_count; i++) output_at[outputs[i].reference] = (long)i;
    if (status) snprintf(error, size, "out of memory reading %s", path);
    free(text);
    return status;
}

static fmi2ValueReference derivative_reference(const Derivatives *table, const long *at,
                                               fmi2ValueReference reference, fmi2Integer order) {
    if (order < 1 || order > MAX_ORDER || reference >= references || at[reference] < 0) return NO_REFERENCE;
    return table[at[reference]].derivative[order - 1];
}

/* -- the export library's calls ------------------------------------------------------------ */

/* The status of a call the export library answered: its fmi2Fatal means pythonfmu has released
   the instance's Python objects (see the file's description). */
static fmi2Status forwarded(Instance *self, fmi2Status status) {
    if (status == fmi2Fatal) {
        self->inner_released = 1;
        release_slave(self);
    }
    give_back(self);  /* the host's Ctrl-C, if pythonfmu took one for a failure */
    return status;
}

/* Messages the model logged in a direct call reach the host through the export library, as
   after any of its calls (a get of nothing). */
static fmi2Status pass_on_messages(Instance *self, fmi2Status status) {
    fmi2Status passed = forwarded(self, api.getReal(self->inner, NULL, 0, NULL));
    return passed > status ? passed : status;
}

/* The host's Python was interrupted (Ctrl-C) or exits during `function`: fmi2Error, said once. */
static fmi2Status interrupted(Instance *self, const char *function) {
    char message[512];
    snprintf(message, sizeof message, "%s: %s: interrupted by the host (KeyboardInterrupt or SystemExit in its "
             "Python, passed on to it); the run stops here", self->name, function);
    log_message(self, fmi2Error, message);
    give_back(self);
    return fmi2Error;
}

static fmi2Status get_real(Instance *self, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    int logged = 0, outcome = self->get_real ? direct_get(self, vr, n, value, &logged) : -1;
    if (outcome == INTERRUPTED) return interrupted(self, "fmi2GetReal");
    if (outcome) return forwarded(self, api.getReal(self->inner, vr, n, value));
    return logged ? pass_on_messages(self, fmi2OK) : fmi2OK;
}

static fmi2Status set_real(Instance *self, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    int logged = 0, outcome = self->set_real ? direct_set(self, vr, n, value, &logged) : -1;
    if (outcome == INTERRUPTED) return interrupted(self, "fmi2SetReal");
    if (outcome) {  /* the export library sets them: the outputs' map no longer knows every input */
        forget_map(self, self->map.active || self->map.wanted);
        return forwarded(self, api.setReal(self->inner, vr, n, value));
    }
    return logged ? pass_on_messages(self, fmi2OK) : fmi2OK;
}

/* -- loading -------------------------------------------------------------------------------- */

#define RESOLVE(member, symbol)                                                   \
    if (!(api.member = dlsym(export_handle, #symbol))) {                          \
        snprintf(error, size, "%s has no function %s", path, #symbol);            \
        return -1;                                                                \
    }

static int load_export_library(char *error, size_t size) {
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", binaries, EXPORT_LIBRARY);
    export_handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!export_handle) {
        snprintf(error, size, "cannot load pythonfmu's export library: %s", dlerror());
        return -1;
    }
    RESOLVE(instantiate, fmi2Instantiate)
    RESOLVE(freeInstance, fmi2FreeInstance)
    RESOLVE(setupExperiment, fmi2SetupExperiment)
    RESOLVE(enterInitializationMode, fmi2EnterInitializationMode)
    RESOLVE(exitInitializationMode, fmi2ExitInitializationMode)
    RESOLVE(terminate, fmi2Terminate)
    RESOLVE(reset, fmi2Reset)
    RESOLVE(getReal, fmi2GetReal)
    RESOLVE(getInteger, fmi2GetInteger)
    RESOLVE(getBoolean, fmi2GetBoolean)
    RESOLVE(getString, fmi2GetString)
    RESOLVE(setReal, fmi2SetReal)
    RESOLVE(setInteger, fmi2SetInteger)
    RESOLVE(setBoolean, fmi2SetBoolean)
    RESOLVE(setString, fmi2SetString)
    RESOLVE(getFMUstate, fmi2GetFMUstate)
    RESOLVE(setFMUstate, fmi2SetFMUstate)
    RESOLVE(freeFMUstate, fmi2FreeFMUstate)
    RESOLVE(serializedFMUstateSize, fmi2SerializedFMUstateSize)
    RESOLVE(serializeFMUstate, fmi2SerializeFMUstate)
    RESOLVE(deSerializeFMUstate, fmi2DeSerializeFMUstate)
    RESOLVE(getDirectionalDerivative, fmi2GetDirectionalDerivative)
    RESOLVE(doStep, fmi2DoStep)
    RESOLVE(cancelStep, fmi2CancelStep)
    RESOLVE(getStatus, fmi2GetStatus)
    RESOLVE(getRealStatus, fmi2GetRealStatus)
    RESOLVE(getIntegerStatus, fmi2GetIntegerStatus)
    RESOLVE(getBooleanStatus, fmi2GetBooleanStatus)
    RESOLVE(getStringStatus, fmi2GetStringStatus)
    api.finalizePythonInterpreter = (void (*)(void))dlsym(export_handle, "finalizePythonInterpreter");
    return 0;
}

/* Everything the first fmi2Instantiate needs; a failure is retried by the next one. fmi2OK, or
   the status to log the reason with. */
static fmi2Status load(char *error, size_t size) {
    pthread_mutex_lock(&load_lock);
    fmi2Status status = fmi2OK;
    if (!export_handle) {
        if (locate(error, size) || read_derivatives(error, size)) status = fmi2Fatal;
        if (!status) status = ensure_python(resources, error, size);
        if (!status && load_export_library(error, size)) status = fmi2Fatal;
        if (!status) load_python_api(resources);
        if (status && export_handle) { dlclose(export_handle); export_handle = NULL; }
    }
    pthread_mutex_unlock(&load_lock);
    return status;
}

/* The export library goes with this one, as it did when it was the FMU's binary itself. */
__attribute__((destructor)) static void unload(void) {
    if (export_handle) dlclose(export_handle);
    free(inputs);
    free(outputs);
    free(input_at);
    free(output_at);
}

/* -- the state machine ---------------------------------------------------------------------- */

/* The instance of c, or NULL when there is none or `function` is illegal in its state (logged,
   and the instance then in its error state; the caller returns fmi2Error). */
static Instance *allowed(fmi2Component c, const char *function, int mask) {
    Instance *self = c;
    if (!self || (self->state & mask)) return self;
    char text[1024], message[1400];
    illegal_call_text(text, sizeof text, function, self->state, mask);
    snprintf(message, sizeof message, "%s: %s", self->name, text);
    log_message(self, fmi2Error, message);
    self->state = state_after(self->state, fmi2Error);
    return NULL;
}

/* A call of `function` on the instance c, legal in its state; the model's Python first catches up with
   what the front stepped in C (catching), except in the calls of every step, which see to it. */
#define BEGIN_AS(function, catching) \
    Instance *self = allowed(c, #function, MASK_##function); \
    if (!self) return fmi2Error; \
    if (catching) catch_up(self);
#define BEGIN(function) BEGIN_AS(function, 1)

/* A status function's answer needs somewhere to go. */
#define STATUS_BEGIN(function) \
    BEGIN(function) \
    if (!value) return settle(self, arrays(self, #function, 1, NULL, NULL), self->state);

/* `status` of a call in the instance's state, which it moves to `next` when the call succeeded. */
static fmi2Status settle(Instance *self, fmi2Status status, int next) {
    self->state = status <= fmi2Warning || status == fmi2Discard ? next : state_after(self->state, status);
    return status;
}

/* -- FMI 2.0 -------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *self = calloc(1, sizeof *self);
    if (!self) return NULL;
    copy_text(self->name, sizeof self->name, instanceName);
    if (functions) {
        self->logger = functions->logger;
        self->environment = functions->componentEnvironment;
        self->callbacks = *functions;
    }
    self->callbacks.logger = relay;
    self->callbacks.componentEnvironment = self;
    self->categories = loggingOn ? EVERY_CATEGORY : 0;
    char error[MESSAGE_SIZE];
    fmi2Status status = fmuType == fmi2CoSimulation ? load(error, sizeof error) : fmi2Error;
    if (fmuType != fmi2CoSimulation) snprintf(error, sizeof error, "the FMU is for co-simulation only");
    if (status) {
        char message[MESSAGE_SIZE + 64];
        snprintf(message, sizeof message, "%s: cannot instantiate: %s", self->name, error);
        log_message(self, status, message);
        free(self);
        return NULL;
    }
    /* one instantiation at a time (the slave it makes is taken in this thread right after) */
    pthread_mutex_lock(&load_lock);
    self->inner = api.instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &self->callbacks, visible,
                                  fmi2True);  /* the front filters (relay) */
    if (self->inner) {
        live_instances++;
        take_slave(self);
    }
    pthread_mutex_unlock(&load_lock);
    if (!self->inner) {
        give_back(self);
        free(self);
        return NULL;
    }
    self->state = STATE_INSTANTIATED;
    return self;
}

/* pythonfmu 0.7 keeps its Python state until the library is finalised, and a library still
   loaded when the process exits has that state released twice (the C++ static destructors
   run first; glibc then aborts now and then). Releasing it when the last instance is freed,
   while the process is healthy, leaves nothing for the exit; the next fmi2Instantiate makes
   a new one. Taken in every state: after the export library's fmi2Fatal only the front's
   record is freed (see the file's description). */
void fmi2FreeInstance(fmi2Component c) {
    Instance *self = c;
    if (!self) return;
    release_slave(self);  /* the outputs' map too, with no catching up: the model goes */
    if (!self->inner_released) api.freeInstance(self->inner);
    free(self);
    pthread_mutex_lock(&load_lock);
    if (--live_instances == 0 && api.finalizePythonInterpreter) api.finalizePythonInterpreter();
    pthread_mutex_unlock(&load_lock);
}

__attribute__((visibility("default"))) void finalizePythonInterpreter(void) {
    if (api.finalizePythonInterpreter) api.finalizePythonInterpreter();
}

/* The host's debug logging, kept by the front (relay filters; the export library logs everything):
   loggingOn applies to every category for nCategories = 0, otherwise to those named (logAll: every
   one), each one of the model description's; the others keep theirs. */
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    BEGIN(fmi2SetDebugLogging)
    if (n && !categories) return settle(self, fmi2Error, self->state);
    unsigned chosen = n ? 0 : EVERY_CATEGORY;
    for (size_t i = 0; i < n; i++) {
        int index = category_index(categories[i]);
        if (index < 0) {
            char known[256] = "", message[MESSAGE_SIZE];
            for (int k = 0; k < LOG_CATEGORY_COUNT; k++)
                strcat(strcat(known, k ? ", " : ""), LOG_CATEGORIES[k]);
            snprintf(message, sizeof message, "%s: fmi2SetDebugLogging: unknown log category \"%.200s\" (the "
                     "model description's: %s)", self->name, categories[i] ? categories[i] : "(null)", known);
            log_message(self, fmi2Error, message);
            return settle(self, fmi2Error, self->state);
        }
        chosen |= index == LOG_CATEGORY_COUNT - 1 ? EVERY_CATEGORY : 1u << index;
    }
    self->categories = on ? self->categories | chosen : self->categories & ~chosen;
    return settle(self, fmi2OK, self->state);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    BEGIN(fmi2SetupExperiment)
    return settle(self, forwarded(self, api.setupExperiment(self->inner, toleranceDefined, tolerance, startTime,
                                                            stopTimeDefined, stopTime)), self->state);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    BEGIN(fmi2EnterInitializationMode)
    return settle(self, forwarded(self, api.enterInitializationMode(self->inner)), STATE_INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    BEGIN(fmi2ExitInitializationMode)
    fmi2Status status = forwarded(self, api.exitInitializationMode(self->inner));
    if (status <= fmi2Warning) forget_map(self, 1);  /* the outputs' map, asked for at the first get */
    return settle(self, status, STATE_STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    BEGIN(fmi2Terminate)
    return settle(self, forwarded(self, api.terminate(self->inner)), STATE_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c) {  /* pythonfmu makes a new Python slave */
    BEGIN(fmi2Reset)
    pthread_mutex_lock(&load_lock);
    fmi2Status status = forwarded(self, api.reset(self->inner));
    if (status <= fmi2Warning) take_slave(self);
    pthread_mutex_unlock(&load_lock);
    return settle(self, status, STATE_INSTANTIATED);
}

/* A get or set of n values: NULL arrays are fmi2Error (logged) unless n is 0. */
static fmi2Status arrays(Instance *self, const char *function, size_t n, const void *vr, const void *value) {
    if (!n || (vr && value)) return fmi2OK;
    char message[512];
    snprintf(message, sizeof message, "%s: %s: %zu values asked with a NULL array", self->name, function, n);
    log_message(self, fmi2Error, message);
    return fmi2Error;
}

#define VALUES_AS(function, catching, call)                                             \
    BEGIN_AS(function, catching)                                                        \
    if (arrays(self, #function, n, vr, value)) return settle(self, fmi2Error, self->state); \
    return settle(self, call, self->state);
#define VALUES(function, call) VALUES_AS(function, 1, call)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    VALUES_AS(fmi2GetReal, 0, get_real(self, vr, n, value))
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    VALUES(fmi2GetInteger, forwarded(self, api.getInteger(self->inner, vr, n, value)))
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    VALUES(fmi2GetBoolean, forwarded(self, api.getBoolean(self->inner, vr, n, value)))
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    VALUES(fmi2GetString, forwarded(self, api.getString(self->inner, vr, n, value)))
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    VALUES_AS(fmi2SetReal, 0, set_real(self, vr, n, value))
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    VALUES(fmi2SetInteger, forwarded(self, api.setInteger(self->inner, vr, n, value)))
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    VALUES(fmi2SetBoolean, forwarded(self, api.setBoolean(self->inner, vr, n, value)))
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    VALUES(fmi2SetString, forwarded(self, api.setString(self->inner, vr, n, value)))
}

/* -- FMU states: the model's (pythonfmu's) with the front's own ---------------------------------- */

typedef struct {
    int state, stepped;
    fmi2Real last_successful;
    fmi2Boolean terminated;
} Machine;

typedef struct {
    Machine machine;
    fmi2FMUstate inner;
} Saved;

static Machine machine_of(const Instance *self) {
    Machine machine = {self->state, self->stepped, self->last_successful, self->terminated};
    return machine;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    BEGIN(fmi2GetFMUstate)
    if (!state) return settle(self, fmi2Error, self->state);
    Saved *saved = *state;
    if (saved && saved->inner) {  /* a state given back to be overwritten: the model's old one freed first */
        fmi2Status freed = forwarded(self, api.freeFMUstate(self->inner, &saved->inner));
        if (freed > fmi2Warning) return settle(self, freed, self->state);
    }
    if (!saved && !(saved = calloc(1, sizeof *saved))) return settle(self, fmi2Error, self->state);
    saved->machine = machine_of(self);
    saved->inner = NULL;
    fmi2Status status = forwarded(self, api.getFMUstate(self->inner, &saved->inner));
    if (status > fmi2Warning) {
        if (!*state) free(saved);
        return settle(self, status, self->state);
    }
    *state = saved;
    return settle(self, status, self->state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    BEGIN(fmi2SetFMUstate)
    Saved *saved = state;
    if (!saved || !saved->inner) return settle(self, fmi2Error, self->state);
    fmi2Status status = forwarded(self, api.setFMUstate(self->inner, saved->inner));
    if (status <= fmi2Warning) {  /* the model's state is another: its outputs' map is asked for again */
        forget_map(self, !(saved->machine.state & (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE)));
        self->stepped = saved->machine.stepped;
        self->last_successful = saved->machine.last_successful;
        self->terminated = saved->machine.terminated;
    }
    return settle(self, status, saved->machine.state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    BEGIN(fmi2FreeFMUstate)
    if (!state || !*state) return settle(self, fmi2OK, self->state);
    Saved *saved = *state;
    fmi2Status status = saved->inner ? forwarded(self, api.freeFMUstate(self->inner, &saved->inner)) : fmi2OK;
    free(saved);
    *state = NULL;
    return settle(self, status, self->state);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    BEGIN(fmi2SerializedFMUstateSize)
    Saved *saved = state;
    if (!saved || !saved->inner || !size) return settle(self, fmi2Error, self->state);
    fmi2Status status = forwarded(self, api.serializedFMUstateSize(self->inner, saved->inner, size));
    if (status <= fmi2Warning) *size += sizeof(Machine);
    return settle(self, status, self->state);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    BEGIN(fmi2SerializeFMUstate)
    Saved *saved = state;
    if (!saved || !saved->inner || !bytes || size < sizeof(Machine)) return settle(self, fmi2Error, self->state);
    memcpy(bytes, &saved->machine, sizeof(Machine));
    return settle(self, forwarded(self, api.serializeFMUstate(self->inner, saved->inner, bytes + sizeof(Machine),
                                                              size - sizeof(Machine))), self->state);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    BEGIN(fmi2DeSerializeFMUstate)
    Saved *saved = calloc(1, sizeof *saved);
    if (!saved || !bytes || !state || size < sizeof(Machine)) {
        free(saved);
        return settle(self, fmi2Error, self->state);
    }
    memcpy(&saved->machine, bytes, sizeof(Machine));
    fmi2Status status = forwarded(self, api.deSerializeFMUstate(self->inner, bytes + sizeof(Machine),
                                                                size - sizeof(Machine), &saved->inner));
    if (status > fmi2Warning || !(saved->machine.state & STATES_ALIVE)) {
        free(saved);
        return settle(self, status > fmi2Warning ? status : fmi2Error, self->state);
    }
    *state = saved;
    return settle(self, status, self->state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t nUnknown,
                                        const fmi2ValueReference known[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    BEGIN(fmi2GetDirectionalDerivative)
    return settle(self, forwarded(self, api.getDirectionalDerivative(self->inner, unknown, nUnknown, known, nKnown,
                                                                     dvKnown, dvUnknown)), self->state);
}

/* -- the derivative interface ------------------------------------------------------------------ */

/* The derivative variables of vr[i] of order[i], or fmi2Error with the culprit logged. */
static fmi2Status map_derivatives(Instance *self, const char *function, const Derivatives *table, const long *at,
                                  const char *kind, const fmi2ValueReference vr[], size_t n,
                                  const fmi2Integer order[], fmi2ValueReference mapped[]) {
    for (size_t i = 0; i < n; i++) {
        mapped[i] = derivative_reference(table, at, vr[i], order[i]);
        if (mapped[i] == NO_REFERENCE) {
            char message[512];
            snprintf(message, sizeof message,
                     "%s: %s: value reference %u is not %s with a derivative of order %d (orders 1 to %d of the "
                     "variables listed in resources/derivatives.txt)",
                     self->name, function, (unsigned)vr[i], kind, (int)order[i], MAX_ORDER);
            log_message(self, fmi2Error, message);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* fmi2SetRealInputDerivatives and fmi2GetRealOutputDerivatives: a set or get of the variables. */
static fmi2Status derivatives(Instance *self, const char *function, int input, const fmi2ValueReference vr[],
                              size_t n, const fmi2Integer order[], fmi2Real value[]) {
    if (n && (!vr || !order || !value)) return arrays(self, function, n, NULL, NULL);
    fmi2ValueReference local[64], *mapped = n <= 64 ? local : malloc(n * sizeof *mapped);
    if (!mapped) return fmi2Error;
    fmi2Status status = input ? map_derivatives(self, function, inputs, input_at, "an input", vr, n, order, mapped)
                              : map_derivatives(self, function, outputs, output_at, "an output", vr, n, order,
                                                mapped);
    if (status == fmi2OK) status = input ? set_real(self, mapped, n, value) : get_real(self, mapped, n, value);
    if (mapped != local) free(mapped);
    return status;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    BEGIN_AS(fmi2SetRealInputDerivatives, 0)
    return settle(self, derivatives(self, "fmi2SetRealInputDerivatives", 1, vr, n, order, (fmi2Real *)value),
                  self->state);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    BEGIN_AS(fmi2GetRealOutputDerivatives, 0)
    return settle(self, derivatives(self, "fmi2GetRealOutputDerivatives", 0, vr, n, order, value), self->state);
}

/* -- stepping ------------------------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    BEGIN_AS(fmi2DoStep, 0)
    if (!self->do_step)
    {
        fmi2Status status = forwarded(self, api.doStep(self->inner, currentCommunicationPoint, communicationStepSize,
                                                       noSetFMUStatePriorToCurrentPoint));
        return settle(self, status, status == fmi2Discard ? STATE_STEP_FAILED : STATE_STEP_COMPLETE);
    }
    int logged = 0;
    fmi2Status status = direct_step(self, currentCommunicationPoint, communicationStepSize, &logged);
    if (status == fmi2Error)  /* the host's interrupt: back to it at once, before any more of the model's Python */
        return settle(self, interrupted(self, "fmi2DoStep"), STATE_STEP_COMPLETE);
    if (logged) status = pass_on_messages(self, status);
    if (status == fmi2Fatal) {
        char message[512];
        snprintf(message, sizeof message, "%s: fmi2DoStep failed at t = %g s: a Python exception in the model "
                 "(logged above); the instance can only be freed", self->name, currentCommunicationPoint);
        log_message(self, fmi2Fatal, message);
        release_slave(self);
    }
    return settle(self, status, status == fmi2Discard ? STATE_STEP_FAILED : STATE_STEP_COMPLETE);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    BEGIN(fmi2CancelStep)
    return settle(self, forwarded(self, api.cancelStep(self->inner)), self->state);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    STATUS_BEGIN(fmi2GetStatus)
    return settle(self, forwarded(self, api.getStatus(self->inner, s, value)), self->state);
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    STATUS_BEGIN(fmi2GetRealStatus)
    if (value && self->stepped && s == fmi2LastSuccessfulTime) {
        *value = self->last_successful;
        return fmi2OK;
    }
    return settle(self, forwarded(self, api.getRealStatus(self->inner, s, value)), self->state);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    STATUS_BEGIN(fmi2GetIntegerStatus)
    return settle(self, forwarded(self, api.getIntegerStatus(self->inner, s, value)), self->state);
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    STATUS_BEGIN(fmi2GetBooleanStatus)
    if (value && self->stepped && s == fmi2Terminated) {
        *value = self->terminated;
        return fmi2OK;
    }
    return settle(self, forwarded(self, api.getBooleanStatus(self->inner, s, value)), self->state);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    STATUS_BEGIN(fmi2GetStringStatus)
    return settle(self, forwarded(self, api.getStringStatus(self->inner, s, value)), self->state);
}
