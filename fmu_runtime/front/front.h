/*
 * What the three parts of the front library share (every FMU's binary, binaries/linux64/<model>.so):
 *
 * - front.c: the FMI 2.0 functions: the state machine (fmi2_states.h), forwarding to pythonfmu's
 *   export library, the derivative interface, loading.
 * - interpreter.c: a Python in the process: the host's, the one a standalone FMU carries, or one
 *   found on the machine; and, when one runs already, what this FMU carries put on its path.
 *   "Why did my FMU not find Python" is answered there.
 * - direct.c: the calls of every communication step made straight into the model's Python.
 * - text.c: text helpers (runtime.h, with interpreter.c's entry points: the system FMUs' too).
 *
 * Everything here is hidden (the library is compiled with -fvisibility=hidden): a host that loads
 * several FMUs with RTLD_GLOBAL must not bind one FMU's front to another's.
 */
#ifndef SUSPENSION_FRONT_H
#define SUSPENSION_FRONT_H

#include <limits.h>
#include <stddef.h>

#include "fmi2Functions.h"
#include "runtime.h"

#define MESSAGE_SIZE 4096
#define PREPARED 24 /* call sites remembered per instance and direction */

/* A call site: its value references and the function the model prepared for them (NULL: the
   model's get_real or set_real serves them). */
typedef struct {
    size_t n;
    fmi2ValueReference *vr; /* its own copy */
    void *call;
} Prepared;

/* Rows on z, their nonzero coefficients only (a plant's are about a third nonzero). */
typedef struct {
    size_t rows, *start;  /* row i: start[i] .. start[i + 1] - 1 */
    unsigned *column;
    double *value;
} Rows;

/* The model's outputs as an affine map of z = [state, inputs, 1] in its current mode (the model's
   output_map, direct.c): while it holds, a get of mapped outputs is answered here, with no entry into
   Python. The state comes back from each fmi2DoStep, the inputs from each fmi2SetReal; where the model's
   step is affine too, the front steps in C and keeps the inputs set, and the model catches up before
   its Python next runs. */
typedef struct {
    int active;                   /* the map holds for the model's current state and inputs */
    int wanted;                   /* ask the model for a map at the next get or step (a new mode) */
    long mode;                    /* the model's output_mode of the map */
    size_t states, inputs, outputs, width;  /* width = states + inputs + 1 */
    double *z;                    /* [state, inputs, 1] */
    Rows rows;                    /* of the outputs, in the order of the model's output references */
    int *input_at, *output_at;    /* by value reference (up to references): z's or rows' index, -1 none */
    size_t references;
    /* the step of the mode as an affine map (the model's step_map) for step_size: the state after it is
       step_rows z while the sum of |guard_rows z| is below bound; step_known: step_size was asked */
    int step_known, steps;
    double step_size, bound;
    Rows step_rows, guard_rows;
    int behind;                   /* the front stepped in C: the model's state and time are z's, time */
    int inputs_behind;            /* inputs were set in z only: the model's are z's */
    double time;
} OutputMap;

/* One instance: pythonfmu's component, its FMI state and what the front needs to log for it. */
typedef struct {
    fmi2Component inner;
    fmi2CallbackLogger logger;               /* the host's */
    fmi2ComponentEnvironment environment;
    fmi2CallbackFunctions callbacks;         /* what pythonfmu is given (it keeps the pointer): the
                                                host's, with front.c's relay as its logger */
    char name[256];
    int state;                 /* fmi2_states.h */
    int inner_released;        /* the export library answered fmi2Fatal: pythonfmu has released its Python
                                  objects already, and freeing them again would crash the host */
    int initialized;           /* fmi2ExitInitializationMode has succeeded since the last reset */
    void *slave, *get_real, *set_real, *do_step, *log_queue; /* the Python slave, its methods and log, or NULL */
    int stepped;               /* a step was taken directly: the two statuses below are the front's */
    fmi2Real last_successful;  /* fmi2LastSuccessfulTime */
    fmi2Boolean terminated;    /* fmi2Terminated: the model asked to end the run */
    Prepared readers[PREPARED], writers[PREPARED];
    int reader_count, writer_count;
    int host_exit;             /* HOST_INTERRUPT (the signal to raise again) or HOST_EXIT (the exception
                                  kept): the host's Python stops (direct.c's pending) */
    void *exit[3];             /* the exception kept: type, value, traceback */
    unsigned categories;       /* the host's debug logging (fmi2Instantiate, fmi2SetDebugLogging): a bit for
                                  each of front.c's LOG_CATEGORIES it is on in */
    OutputMap map;
} Instance;

enum { HOST_INTERRUPT = 1, HOST_EXIT = 2 };

/* front.c */
void log_message(const Instance *self, fmi2Status status, const char *message);

/* direct.c: direct_get and direct_set return 0, -1 (not plain: the export library serves the call)
   or INTERRUPTED (the host's Ctrl-C or SystemExit: the call ends, see direct.c's pending). */
#define INTERRUPTED (-2)
void load_python_api(const char *resources);
void take_slave(Instance *self);
void release_slave(Instance *self);
int direct_get(Instance *self, const fmi2ValueReference vr[], size_t n, fmi2Real value[], int *logged);
int direct_set(Instance *self, const fmi2ValueReference vr[], size_t n, const fmi2Real value[], int *logged);
fmi2Status direct_step(Instance *self, fmi2Real time, fmi2Real step, int *logged);
void forget_map(Instance *self, int wanted);  /* the map no longer holds; ask for one at the next get? */
void catch_up(Instance *self);  /* the state and time the front stepped to in C, into the model's Python */
void give_back(Instance *self);

#endif
