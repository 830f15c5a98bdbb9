/*
 * The binary of every FMU of the project: binaries/linux64/<model>.so.
 *
 * pythonfmu's export library (binaries/linux64/pythonfmu-export.so beside this one) runs the
 * FMU's Python model but does not link the Python runtime: it takes the Python C API from the
 * process. This front library makes the FMU load in any FMI 2.0 host:
 *
 * - In a host that has Python (fmpy, libcosimpy, ecospy) it loads nothing of Python.
 * - In a host without Python (a C tool that dlopens the FMU with RTLD_LOCAL) it loads, in this
 *   order: the Python a standalone FMU carries (resources/python: its libpython, standard library
 *   and packages, and the libraries they need beyond glibc); else the first interpreter of the
 *   machine that passes resources/interpreter_query.py (a shared libpython, its standard library,
 *   and every module of resources/requirements.txt importable), of: the one named by the
 *   environment variable SUSPENSION_FMU_PYTHON, the one recorded at build time
 *   (resources/interpreter.txt), python3 and python3.N (N from 9 to 14) on the host's PATH,
 *   /usr/bin/python3 and /usr/local/bin/python3. Another minor version than the build's is
 *   fine: the FMU's code is pure Python. The search runs once per process.
 *   libpython is loaded with RTLD_GLOBAL, so that the export library and the C extension
 *   modules (math, numpy) see its symbols, and initialised without signal handlers.
 *   No usable interpreter makes fmi2Instantiate log every candidate tried, why each failed and
 *   the ways out, with status fmi2Fatal, and return NULL: the host is never brought down.
 * - Every FMI call is forwarded to the export library, except the two functions of the
 *   standard derivative interface, which pythonfmu does not implement:
 *   fmi2SetRealInputDerivatives and fmi2GetRealOutputDerivatives (orders 1 and 2) are
 *   fmi2SetReal and fmi2GetReal calls on the model's internal derivative variables, whose
 *   value references resources/derivatives.txt lists. One call of either, for any mix of
 *   variables and orders, is one call into Python.
 * - The calls of every communication step (fmi2GetReal, fmi2SetReal, the two derivative
 *   functions and fmi2DoStep) go straight to the model's Python through the Python C API, which
 *   spares pythonfmu's per-call work (about 1 us of 2): a get or set to a function the model
 *   prepared for that call site (prepared_reader; a set into the dictionary and keys that
 *   prepared_writer gives, without a Python frame), a step to its do_step.
 *   Whatever is not plain goes the way pythonfmu goes: a get or set that raised is cleared and
 *   repeated through the export library, which reports it as pythonfmu does (fmi2Fatal, its
 *   message logged); a step that raised is fmi2Fatal; do_step returning False is fmi2Discard
 *   with fmi2Terminated true. Messages the model logged are passed on through the export
 *   library.
 *   SUSPENSION_FMU_DIRECT=0 sends every call through the export library (for comparison).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fmi2Functions.h"

#define OVERRIDE_VARIABLE "SUSPENSION_FMU_PYTHON"
#define EXPORT_LIBRARY "pythonfmu-export.so"
#define MAX_ORDER 2
#define NO_REFERENCE ((fmi2ValueReference)-1)
#define MESSAGE_SIZE 4096

extern char **environ;

/* One instance: pythonfmu's component and what the front needs to log for it. */
#define PREPARED 24  /* call sites remembered per instance and direction */

/* A call site: its value references and the function the model prepared for them (NULL: the
   model's get_real or set_real serves them). */
typedef struct {
    size_t n;
    fmi2ValueReference *vr;  /* its own copy */
    void *call;
} Prepared;

typedef struct {
    fmi2Component inner;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    char name[256];
    void *slave, *get_real, *set_real, *do_step, *log_queue;  /* the Python slave, its methods and log, or NULL */
    int stepped;              /* a step was taken directly: the two statuses below are the front's */
    fmi2Real last_successful;  /* fmi2LastSuccessfulTime */
    fmi2Boolean terminated;    /* fmi2Terminated: the model asked to end the run */
    Prepared readers[PREPARED], writers[PREPARED];
    int reader_count, writer_count;
} Instance;

/* A variable with derivatives: its value reference, then those of orders 1..MAX_ORDER. */
typedef struct {
    fmi2ValueReference reference;
    fmi2ValueReference derivative[MAX_ORDER];
} Derivatives;

typedef struct {
    char executable[PATH_MAX];
    char library[PATH_MAX];
    char home[PATH_MAX];
    char path[16384];
    char version[32];
    char missing[1024];
} Interpreter;

static struct {
    fmi2SetDebugLoggingTYPE *setDebugLogging;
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

/* The Python C API, from the process (the host's Python, or the one loaded here). */
typedef void PyObject;
static struct {
    int (*GILState_Ensure)(void);
    void (*GILState_Release)(int);
    PyObject *(*List_New)(ssize_t);
    int (*List_SetItem)(PyObject *, ssize_t, PyObject *);
    PyObject *(*List_GetItem)(PyObject *, ssize_t);
    ssize_t (*List_Size)(PyObject *);
    PyObject *(*Tuple_GetItem)(PyObject *, ssize_t);
    ssize_t (*Tuple_Size)(PyObject *);
    PyObject *(*Object_CallMethod)(PyObject *, const char *, const char *, ...);
    int (*Object_IsTrue)(PyObject *);
    PyObject *(*Long_FromUnsignedLong)(unsigned long);
    PyObject *(*Float_FromDouble)(double);
    double (*Float_AsDouble)(PyObject *);
    PyObject *(*Object_CallFunctionObjArgs)(PyObject *, ...);
    PyObject *(*Object_GetAttrString)(PyObject *, const char *);
    PyObject *(*Import_ImportModule)(const char *);
    int (*Dict_SetItem)(PyObject *, PyObject *, PyObject *);
    int (*Object_SetAttr)(PyObject *, PyObject *, PyObject *);
    PyObject *(*Unicode_InternFromString)(const char *);
    PyObject *output_cache;  /* the name "_output_cache" */
    PyObject *(*Err_Occurred)(void);
    void (*Err_Clear)(void);
    void (*DecRef)(PyObject *);
    PyObject *None;
    int ready;
} py;
static char runtime_module[512];  /* <package>.fmu_runtime.fmi_slave of this FMU */

static pthread_mutex_t load_lock = PTHREAD_MUTEX_INITIALIZER;
static void *export_handle;
static int live_instances;
static char resources[PATH_MAX], binaries[PATH_MAX];  /* the FMU's folders */
static Derivatives *inputs, *outputs;
static size_t input_count, output_count;

/* -- small helpers ------------------------------------------------------------------------- */

static void copy(char *target, size_t size, const char *source) {
    snprintf(target, size, "%s", source ? source : "");
}

static void log_message(const Instance *self, fmi2Status status, const char *message) {
    if (!self || !self->logger) return;
    const char *category = status == fmi2Fatal ? "logStatusFatal" : "logStatusError";
    if (strchr(message, '%'))  /* the message is a format: a '%' in it goes as an argument */
        self->logger(self->environment, self->name, status, category, "%s", message);
    else  /* as it is, for a logger that does not format */
        self->logger(self->environment, self->name, status, category, message);
}

static char *read_file(const char *path) {
    FILE *file = fopen(path, "rb");
    if (!file) return NULL;
    size_t size = 0, capacity = 4096;
    char *text = malloc(capacity);
    size_t count;
    while (text && (count = fread(text + size, 1, capacity - size - 1, file)) > 0) {
        size += count;
        if (capacity - size < 2) {
            char *grown = realloc(text, capacity *= 2);
            if (!grown) { free(text); text = NULL; }
            else text = grown;
        }
    }
    fclose(file);
    if (text) text[size] = '\0';
    return text;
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
        if (up == 0) copy(binaries, sizeof binaries, library);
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
    if (status) snprintf(error, size, "out of memory reading %s", path);
    free(text);
    return status;
}

static fmi2ValueReference derivative_reference(const Derivatives *table, size_t count, fmi2ValueReference reference,
                                               fmi2Integer order) {
    if (order < 1 || order > MAX_ORDER) return NO_REFERENCE;
    for (size_t i = 0; i < count; i++)
        if (table[i].reference == reference) return table[i].derivative[order - 1];
    return NO_REFERENCE;
}

/* -- Python --------------------------------------------------------------------------------- */

/* key=value lines into an Interpreter; 0 if library, home and version are there. */
static int parse_interpreter(const char *text, Interpreter *python) {
    memset(python, 0, sizeof *python);
    const char *line = text;
    while (line && *line) {
        const char *end = strchr(line, '\n');
        size_t length = end ? (size_t)(end - line) : strlen(line);
        const char *equals = memchr(line, '=', length);
        if (equals) {
            size_t key = (size_t)(equals - line), value = length - key - 1;
            char *field = NULL;
            size_t capacity = 0;
#define FIELD(name) if (key == strlen(#name) && !strncmp(line, #name, key)) { field = python->name; capacity = sizeof python->name; }
            FIELD(executable) FIELD(library) FIELD(home) FIELD(path) FIELD(version) FIELD(missing)
#undef FIELD
            if (field && value < capacity) { memcpy(field, equals + 1, value); field[value] = '\0'; }
        }
        line = end ? end + 1 : NULL;
    }
    return python->library[0] && python->home[0] && python->version[0] ? 0 : -1;
}

/* Run argv[0] with argv, its standard output and error into output; the exit status, or -1. */
static int run(char *const argv[], char *output, size_t size) {
    int pipe_ends[2];
    if (pipe(pipe_ends)) return -1;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, pipe_ends[1], 1);
    posix_spawn_file_actions_adddup2(&actions, pipe_ends[1], 2);
    posix_spawn_file_actions_addclose(&actions, pipe_ends[0]);
    pid_t pid;
    int spawned = posix_spawn(&pid, argv[0], &actions, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    close(pipe_ends[1]);
    size_t used = 0;
    ssize_t count;
    char rest[512];
    while ((count = used + 1 < size ? read(pipe_ends[0], output + used, size - used - 1)
                                    : read(pipe_ends[0], rest, sizeof rest)) > 0)  /* the rest is drained */
        if (used + 1 < size) used += (size_t)count;
    output[used] = '\0';
    close(pipe_ends[0]);
    if (spawned) return -1;
    int status;
    if (waitpid(pid, &status, 0) != pid) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static const char *advice(void) {
    return "Ways out: install the packages of resources/requirements.txt for one of these interpreters; name "
           "another with the environment variable " OVERRIDE_VARIABLE "=/path/to/python3 (it needs a shared "
           "libpython); rebuild the FMUs for it with 'suspension build --python /path/to/python3'; or take the "
           "standalone FMUs (fmus/standalone/, 'suspension build --standalone'), which carry their own Python.";
}

/* The interpreters to try, in order: the override, the one recorded at build time, python3 and
   python3.N (N from 9 to 14) on the host's PATH, then /usr/bin/python3 and /usr/local/bin/python3. */
#define MAX_CANDIDATES 24
typedef struct {
    char label[64];
    char executable[PATH_MAX];
} Candidate;

static int add_candidate(Candidate *list, int count, const char *label, const char *executable) {
    if (count >= MAX_CANDIDATES || !executable || !*executable) return count;
    char resolved[PATH_MAX];
    const char *key = realpath(executable, resolved) ? resolved : executable;
    for (int i = 0; i < count; i++) {  /* the same interpreter under another name is tried once */
        char other[PATH_MAX];
        if (!strcmp(list[i].executable, executable) ||
            (realpath(list[i].executable, other) && !strcmp(other, key))) return count;
    }
    copy(list[count].label, sizeof list[count].label, label);
    copy(list[count].executable, sizeof list[count].executable, executable);
    return count + 1;
}

/* The first executable ``name`` in the directories of PATH, or "". */
static void on_path(const char *name, char *found, size_t size) {
    found[0] = '\0';
    const char *path = getenv("PATH");
    while (path && *path) {
        const char *end = strchr(path, ':');
        size_t length = end ? (size_t)(end - path) : strlen(path);
        if (length) {
            snprintf(found, size, "%.*s/%s", (int)length, path, name);
            if (!access(found, X_OK)) return;
        }
        path = end ? end + 1 : NULL;
    }
    found[0] = '\0';
}

static int candidates(Candidate *list) {
    int count = 0;
    count = add_candidate(list, count, OVERRIDE_VARIABLE, getenv(OVERRIDE_VARIABLE));
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/interpreter.txt", resources);
    char *text = read_file(path);
    Interpreter recorded;
    if (text) {  /* its executable is asked again: the machine may have changed since the build */
        parse_interpreter(text, &recorded);
        count = add_candidate(list, count, "recorded at build time", recorded.executable);
    }
    free(text);
    char name[32], found[PATH_MAX];
    for (int minor = -1; minor <= 14; minor++) {
        if (minor >= 0 && minor < 9) continue;
        if (minor < 0) copy(name, sizeof name, "python3");
        else snprintf(name, sizeof name, "python3.%d", minor);
        on_path(name, found, sizeof found);
        char label[64];
        snprintf(label, sizeof label, "%s on PATH", name);
        count = add_candidate(list, count, label, found);
    }
    count = add_candidate(list, count, "/usr/bin/python3", "/usr/bin/python3");
    count = add_candidate(list, count, "/usr/local/bin/python3", "/usr/local/bin/python3");
    return count;
}

/* Ask ``executable`` the query; 0 and *python filled if it can run the FMU, else why not in reason. */
static int ask(const char *executable, Interpreter *python, char *reason, size_t size) {
    if (access(executable, X_OK)) {
        snprintf(reason, size, "not there");
        return -1;
    }
    char query[PATH_MAX + 32], requirements[PATH_MAX + 32], output[MESSAGE_SIZE];
    snprintf(query, sizeof query, "%s/interpreter_query.py", resources);
    snprintf(requirements, sizeof requirements, "@%s/requirements.txt", resources);
    char *argv[] = {(char *)executable, "-I", query, requirements, NULL};
    int status = run(argv, output, sizeof output);
    memset(python, 0, sizeof *python);
    parse_interpreter(output, python);
    if (status != 0 || !python->version[0]) {
        output[strcspn(output, "\n")] = '\0';
        snprintf(reason, size, "did not answer the query (%s)", output[0] ? output : "no output");
        return -1;
    }
    char stdlib[PATH_MAX + 64];
    snprintf(stdlib, sizeof stdlib, "%s/lib/python%s/os.py", python->home, python->version);
    if (!python->library[0] || access(python->library, R_OK))
        snprintf(reason, size, "Python %s without a shared libpython", python->version);
    else if (access(stdlib, R_OK))
        snprintf(reason, size, "Python %s without its standard library at %s", python->version, stdlib);
    else if (python->missing[0])
        snprintf(reason, size, "Python %s cannot import %s", python->version, python->missing);
    else
        return 0;
    return -1;
}

/* The interpreter to load: the first candidate that passes the query, found once per process. */
static int find_interpreter(Interpreter *python, char *error, size_t size) {
    static int searched, found;
    static Interpreter chosen;
    static char failure[MESSAGE_SIZE];
    if (!searched) {
        searched = 1;
        Candidate list[MAX_CANDIDATES];
        int count = candidates(list);
        size_t used = (size_t)snprintf(failure, sizeof failure, "no usable Python found; tried: %s",
                                       getenv(OVERRIDE_VARIABLE) && *getenv(OVERRIDE_VARIABLE) ? ""
                                       : OVERRIDE_VARIABLE " (not set); ");
        for (int i = 0; i < count && !found; i++) {
            char reason[1024];
            if (!ask(list[i].executable, &chosen, reason, sizeof reason)) {
                found = 1;
                copy(chosen.executable, sizeof chosen.executable, list[i].executable);
            } else if (used < sizeof failure)
                used += (size_t)snprintf(failure + used, sizeof failure - used, "%s (%s): %s; ", list[i].label,
                                         list[i].executable, reason);
        }
        if (!found && used < sizeof failure) snprintf(failure + used, sizeof failure - used, "%s", advice());
    }
    if (!found) {
        copy(error, size, failure);
        return -1;
    }
    *python = chosen;
    return 0;
}

/* The Python a standalone FMU carries (resources/python/runtime.txt, paths relative to its folder):
   1 and *python filled if there, with the libraries it needs beyond glibc loaded (libraries.txt,
   dependencies first: the dynamic loader then finds them by their SONAME); 0 if the FMU carries
   none; -1 with the reason if it cannot be loaded. */
static int bundled_runtime(Interpreter *python, char *error, size_t size) {
    char folder[PATH_MAX], path[PATH_MAX + 32];
    snprintf(folder, sizeof folder, "%s/python", resources);
    snprintf(path, sizeof path, "%s/runtime.txt", folder);
    char *text = read_file(path);
    if (!text) return 0;
    Interpreter relative;
    int status = parse_interpreter(text, &relative);
    free(text);
    if (status) {
        snprintf(error, size, "%s does not name the runtime the FMU carries", path);
        return -1;
    }
    memset(python, 0, sizeof *python);
    snprintf(python->executable, sizeof python->executable, "the Python this FMU carries (%s)", folder);
    snprintf(python->library, sizeof python->library, "%s/%s", folder, relative.library);
    snprintf(python->home, sizeof python->home, "%s", folder);
    snprintf(python->path, sizeof python->path, "%s/%s", folder, relative.path);
    copy(python->version, sizeof python->version, relative.version);
    snprintf(path, sizeof path, "%s/libraries.txt", folder);
    char *list = read_file(path);
    for (char *line = list ? strtok(list, "\n") : NULL; line; line = strtok(NULL, "\n")) {
        char library[PATH_MAX + 256];
        snprintf(library, sizeof library, "%s/%s", folder, line);
        if (!dlopen(library, RTLD_NOW | RTLD_LOCAL)) {
            snprintf(error, size, "cannot load %s, which the Python this FMU carries needs: %s", library, dlerror());
            free(list);
            return -1;
        }
    }
    free(list);
    return 1;
}

/* Python in the process: the host's, the one a standalone FMU carries, or the first interpreter of
   the machine that can run the FMU (find_interpreter), loaded and initialised here. */
static int ensure_python(char *error, size_t size) {
    int (*is_initialized)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (is_initialized && is_initialized()) return 0;  /* the host is Python: nothing to load */
    Interpreter python;
    int carried = bundled_runtime(&python, error, size);
    if (carried < 0 || (!carried && find_interpreter(&python, error, size))) return -1;
    char source[PATH_MAX + 16];
    snprintf(source, sizeof source, "of %s", python.executable);
    void *library = dlopen(python.library, RTLD_NOW | RTLD_GLOBAL);
    if (!library) {
        snprintf(error, size, "cannot load %s, the Python %s %s: %s. %s", python.library, python.version, source,
                 dlerror(), advice());
        return -1;
    }
    is_initialized = (int (*)(void))dlsym(library, "Py_IsInitialized");
    void (*initialize)(int) = (void (*)(int))dlsym(library, "Py_InitializeEx");
    void *(*save_thread)(void) = (void *(*)(void))dlsym(library, "PyEval_SaveThread");
    int (*run_string)(const char *) = (int (*)(const char *))dlsym(library, "PyRun_SimpleString");
    if (!is_initialized || !initialize || !save_thread || !run_string) {
        snprintf(error, size, "%s is not a Python runtime library (no Py_InitializeEx). %s", python.library, advice());
        return -1;
    }
    if (!is_initialized()) {
        /* Python reads its home and module path from the environment when it starts; the
           host's environment is restored right after. No signal handlers: they are the host's. */
        char *old_home = getenv("PYTHONHOME") ? strdup(getenv("PYTHONHOME")) : NULL;
        char *old_path = getenv("PYTHONPATH") ? strdup(getenv("PYTHONPATH")) : NULL;
        char *old_user = getenv("PYTHONNOUSERSITE") ? strdup(getenv("PYTHONNOUSERSITE")) : NULL;
        setenv("PYTHONHOME", python.home, 1);
        if (python.path[0]) setenv("PYTHONPATH", python.path, 1);
        if (carried) setenv("PYTHONNOUSERSITE", "1", 1);  /* the user's packages must not stand in for the FMU's */
        initialize(0);
        if (old_home) setenv("PYTHONHOME", old_home, 1); else unsetenv("PYTHONHOME");
        if (old_path) setenv("PYTHONPATH", old_path, 1); else unsetenv("PYTHONPATH");
        if (old_user) setenv("PYTHONNOUSERSITE", old_user, 1); else unsetenv("PYTHONNOUSERSITE");
        free(old_home);
        free(old_path);
        free(old_user);
        if (!is_initialized()) {
            snprintf(error, size, "the Python %s %s (%s) did not start. %s", python.version, source, python.library,
                     advice());
            return -1;
        }
        run_string("import sys\nif not getattr(sys, 'argv', None):\n    sys.argv = ['']\n");
        save_thread();  /* every FMI call takes the GIL for itself (pythonfmu's PyGILState_Ensure) */
    }
    return 0;
}

/* -- the direct calls ---------------------------------------------------------------------- */

#define PY(member, symbol) if (!(*(void **)&py.member = dlsym(RTLD_DEFAULT, symbol))) return;

/* The C API for the direct calls; without all of it (or with SUSPENSION_FMU_DIRECT=0) every
   call goes through the export library. */
static void load_python_api(void) {
    const char *direct = getenv("SUSPENSION_FMU_DIRECT");
    if (direct && !strcmp(direct, "0")) return;
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/slavemodule.txt", resources);
    char *entry = read_file(path);
    if (!entry) return;
    entry[strcspn(entry, "\r\n")] = '\0';
    size_t length = strlen(entry);
    if (length < 7 || strcmp(entry + length - 6, "_slave")) { free(entry); return; }
    entry[length - 6] = '\0';  /* the entry module <package>_slave: the package */
    snprintf(runtime_module, sizeof runtime_module, "%s.fmu_runtime.fmi_slave", entry);
    free(entry);
    PY(GILState_Ensure, "PyGILState_Ensure") PY(GILState_Release, "PyGILState_Release")
    PY(List_New, "PyList_New") PY(List_SetItem, "PyList_SetItem") PY(List_GetItem, "PyList_GetItem")
    PY(List_Size, "PyList_Size") PY(Long_FromUnsignedLong, "PyLong_FromUnsignedLong")
    PY(Tuple_GetItem, "PyTuple_GetItem") PY(Tuple_Size, "PyTuple_Size") PY(Object_CallMethod, "PyObject_CallMethod")
    PY(Object_IsTrue, "PyObject_IsTrue")
    PY(Float_FromDouble, "PyFloat_FromDouble") PY(Float_AsDouble, "PyFloat_AsDouble")
    PY(Object_CallFunctionObjArgs, "PyObject_CallFunctionObjArgs")
    PY(Object_GetAttrString, "PyObject_GetAttrString")
    PY(Import_ImportModule, "PyImport_ImportModule") PY(Err_Occurred, "PyErr_Occurred") PY(Err_Clear, "PyErr_Clear")
    PY(Dict_SetItem, "PyDict_SetItem") PY(Object_SetAttr, "PyObject_SetAttr")
    PY(Unicode_InternFromString, "PyUnicode_InternFromString")
    PY(DecRef, "Py_DecRef") PY(None, "_Py_NoneStruct")
    py.ready = 1;
}

static void forget_prepared(Prepared *prepared, int *count) {
    for (int i = 0; i < *count; i++) {
        if (prepared[i].call) py.DecRef(prepared[i].call);
        free(prepared[i].vr);
        prepared[i].vr = NULL;
    }
    *count = 0;
}

static void release_slave(Instance *self) {
    if (!py.ready || !self->get_real) return;
    int gil = py.GILState_Ensure();
    forget_prepared(self->readers, &self->reader_count);
    forget_prepared(self->writers, &self->writer_count);
    py.DecRef(self->slave);
    py.DecRef(self->get_real);
    py.DecRef(self->set_real);
    py.DecRef(self->do_step);
    py.DecRef(self->log_queue);
    py.GILState_Release(gil);
    self->slave = self->get_real = self->set_real = self->do_step = self->log_queue = NULL;
}

/* The slave the export library has just made in this thread (DeclaredSlave.__init__ leaves it
   for the runtime's take_latest()): its methods for the direct calls. */
static void take_slave(Instance *self) {
    release_slave(self);
    if (!py.ready) return;
    int gil = py.GILState_Ensure();
    PyObject *module = py.Import_ImportModule(runtime_module);
    PyObject *slave = module ? py.Object_CallMethod(module, "take_latest", NULL) : NULL;
    if (slave && slave != py.None) {
        self->slave = slave;
        slave = NULL;  /* kept */
        self->get_real = py.Object_GetAttrString(self->slave, "get_real");
        self->set_real = py.Object_GetAttrString(self->slave, "set_real");
        self->do_step = py.Object_GetAttrString(self->slave, "do_step");
        self->log_queue = py.Object_GetAttrString(self->slave, "log_queue");
    }
    if (!self->get_real || !self->set_real || !self->do_step || !self->log_queue) {
        if (self->slave) py.DecRef(self->slave);
        if (self->get_real) py.DecRef(self->get_real);
        if (self->set_real) py.DecRef(self->set_real);
        if (self->do_step) py.DecRef(self->do_step);
        if (self->log_queue) py.DecRef(self->log_queue);
        self->slave = self->get_real = self->set_real = self->do_step = self->log_queue = NULL;
    }
    self->stepped = 0;
    self->terminated = fmi2False;
    if (py.Err_Occurred()) py.Err_Clear();
    if (slave) py.DecRef(slave);
    if (module) py.DecRef(module);
    py.GILState_Release(gil);
}

static PyObject *reference_list(const fmi2ValueReference vr[], size_t n) {
    PyObject *list = py.List_New((ssize_t)n);
    for (size_t i = 0; list && i < n; i++) py.List_SetItem(list, (ssize_t)i, py.Long_FromUnsignedLong(vr[i]));
    return list;
}

/* The prepared function of a call site (GIL held): remembered, or asked of the model once
   (prepared_reader or prepared_writer); NULL when the model's get_real or set_real serves it. */
static PyObject *prepared(Instance *self, Prepared *sites, int *count, const char *method,
                          const fmi2ValueReference vr[], size_t n) {
    for (int i = 0; i < *count; i++)
        if (sites[i].n == n && !memcmp(sites[i].vr, vr, n * sizeof *vr)) return sites[i].call;
    fmi2ValueReference *copy = *count < PREPARED ? malloc((n ? n : 1) * sizeof *copy) : NULL;
    if (!copy) return NULL;
    PyObject *references = reference_list(vr, n);
    PyObject *call = references ? py.Object_CallMethod(self->slave, method, "(O)", references) : NULL;
    if (references) py.DecRef(references);
    if (py.Err_Occurred()) py.Err_Clear();
    if (call == py.None) { py.DecRef(call); call = NULL; }
    Prepared *site = &sites[(*count)++];
    site->n = n;
    site->vr = memcpy(copy, vr, n * sizeof *vr);
    site->call = call;
    return call;
}

/* The outputs vr in Python; -1 (nothing written, no error left) when it did not go plainly. */
static int direct_get(Instance *self, const fmi2ValueReference vr[], size_t n, fmi2Real value[], int *logged) {
    int gil = py.GILState_Ensure(), status = -1;
    PyObject *reader = prepared(self, self->readers, &self->reader_count, "prepared_reader", vr, n);
    if (reader) {
        PyObject *result = py.Object_CallFunctionObjArgs(reader, NULL);
        if (result && py.Tuple_Size(result) == (ssize_t)n) {
            status = 0;
            for (size_t i = 0; i < n; i++) value[i] = py.Float_AsDouble(py.Tuple_GetItem(result, (ssize_t)i));
        }
        if (result) py.DecRef(result);
    } else {
        PyObject *references = reference_list(vr, n);
        PyObject *result = references ? py.Object_CallFunctionObjArgs(self->get_real, references, NULL) : NULL;
        if (result && py.List_Size(result) == (ssize_t)n) {
            status = 0;
            for (size_t i = 0; i < n; i++) value[i] = py.Float_AsDouble(py.List_GetItem(result, (ssize_t)i));
        }
        if (result) py.DecRef(result);
        if (references) py.DecRef(references);
    }
    if (py.Err_Occurred()) { py.Err_Clear(); status = -1; }
    *logged = py.List_Size(self->log_queue) > 0;
    py.GILState_Release(gil);
    return status;
}

/* The inputs vr in Python: into the dictionary the model's prepared_writer gave for them, under its
   keys, the model's output cache then cleared (no Python frame: these are most of a step's calls);
   without a prepared writer, through the model's set_real. */
static int direct_set(Instance *self, const fmi2ValueReference vr[], size_t n, const fmi2Real value[], int *logged) {
    int gil = py.GILState_Ensure(), status = -1;
    PyObject *writer = prepared(self, self->writers, &self->writer_count, "prepared_writer", vr, n);
    if (writer && py.Tuple_Size(writer) == 2) {
        PyObject *inputs = py.Tuple_GetItem(writer, 0), *keys = py.Tuple_GetItem(writer, 1);
        status = py.Tuple_Size(keys) == (ssize_t)n ? 0 : -1;
        for (size_t i = 0; !status && i < n; i++) {
            PyObject *number = py.Float_FromDouble(value[i]);
            status = number ? py.Dict_SetItem(inputs, py.Tuple_GetItem(keys, (ssize_t)i), number) : -1;
            if (number) py.DecRef(number);
        }
        if (!status) {
            if (!py.output_cache) py.output_cache = py.Unicode_InternFromString("_output_cache");
            status = py.output_cache ? py.Object_SetAttr(self->slave, py.output_cache, py.None) : -1;
        }
    } else {
        PyObject *values = py.List_New((ssize_t)n), *references = values ? reference_list(vr, n) : NULL;
        for (size_t i = 0; references && i < n; i++)
            py.List_SetItem(values, (ssize_t)i, py.Float_FromDouble(value[i]));
        PyObject *result = references ? py.Object_CallFunctionObjArgs(self->set_real, references, values, NULL) : NULL;
        if (result) { status = 0; py.DecRef(result); }
        if (references) py.DecRef(references);
        if (values) py.DecRef(values);
    }
    if (py.Err_Occurred()) { py.Err_Clear(); status = -1; }
    *logged = py.List_Size(self->log_queue) > 0;
    py.GILState_Release(gil);
    return status;
}

/* do_step(t, h) in Python, as pythonfmu's fmi2DoStep: True is fmi2OK, False fmi2Discard with
   fmi2Terminated; an exception (which the model has logged) fmi2Fatal. */
static fmi2Status direct_step(Instance *self, fmi2Real time, fmi2Real step, int *logged) {
    int gil = py.GILState_Ensure();
    PyObject *start = py.Float_FromDouble(time), *size = py.Float_FromDouble(step);
    PyObject *result = start && size ? py.Object_CallFunctionObjArgs(self->do_step, start, size, NULL) : NULL;
    int done = result ? py.Object_IsTrue(result) : -1;
    if (result) py.DecRef(result);
    if (start) py.DecRef(start);
    if (size) py.DecRef(size);
    if (py.Err_Occurred()) { py.Err_Clear(); done = -1; }
    *logged = py.List_Size(self->log_queue) > 0;
    py.GILState_Release(gil);
    self->stepped = 1;
    if (done == 1) {
        self->last_successful = time + step;
        return fmi2OK;
    }
    self->last_successful = time;
    if (done == 0) {
        self->terminated = fmi2True;
        return fmi2Discard;
    }
    return fmi2Fatal;
}

/* Messages the model logged in a direct call reach the host through the export library, as
   after any of its calls (a get of nothing). */
static fmi2Status pass_on_messages(Instance *self, fmi2Status status) {
    fmi2Status passed = api.getReal(self->inner, NULL, 0, NULL);
    return passed > status ? passed : status;
}

static fmi2Status get_real(Instance *self, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    int logged = 0;
    if (!self->get_real || direct_get(self, vr, n, value, &logged)) return api.getReal(self->inner, vr, n, value);
    return logged ? pass_on_messages(self, fmi2OK) : fmi2OK;
}

static fmi2Status set_real(Instance *self, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    int logged = 0;
    if (!self->set_real || direct_set(self, vr, n, value, &logged)) return api.setReal(self->inner, vr, n, value);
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
    RESOLVE(setDebugLogging, fmi2SetDebugLogging)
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

/* Everything the first fmi2Instantiate needs; a failure is retried by the next one. */
static int load(char *error, size_t size) {
    pthread_mutex_lock(&load_lock);
    int status = 0;
    if (!export_handle) {
        status = locate(error, size);
        if (!status) status = read_derivatives(error, size);
        if (!status) status = ensure_python(error, size);
        if (!status) status = load_export_library(error, size);
        if (!status) load_python_api();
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
}

/* -- FMI 2.0 -------------------------------------------------------------------------------- */

#define INNER(c) (((Instance *)(c))->inner)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *self = calloc(1, sizeof *self);
    if (!self) return NULL;
    copy(self->name, sizeof self->name, instanceName);
    if (functions) {
        self->logger = functions->logger;
        self->environment = functions->componentEnvironment;
    }
    char error[MESSAGE_SIZE];
    if (load(error, sizeof error)) {
        char message[MESSAGE_SIZE + 64];
        snprintf(message, sizeof message, "%s: cannot instantiate: %s", self->name, error);
        log_message(self, fmi2Fatal, message);
        free(self);
        return NULL;
    }
    /* one instantiation at a time (the slave it makes is taken in this thread right after) */
    pthread_mutex_lock(&load_lock);
    self->inner = api.instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn);
    if (self->inner) {
        live_instances++;
        take_slave(self);
    }
    pthread_mutex_unlock(&load_lock);
    if (!self->inner) {
        free(self);
        return NULL;
    }
    return self;
}

/* pythonfmu 0.7 keeps its Python state until the library is finalised, and a library still
   loaded when the process exits has that state released twice (the C++ static destructors
   run first; glibc then aborts now and then). Releasing it when the last instance is freed,
   while the process is healthy, leaves nothing for the exit; the next fmi2Instantiate makes
   a new one. */
void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    release_slave(c);
    api.freeInstance(INNER(c));
    free(c);
    pthread_mutex_lock(&load_lock);
    if (--live_instances == 0 && api.finalizePythonInterpreter) api.finalizePythonInterpreter();
    pthread_mutex_unlock(&load_lock);
}

void finalizePythonInterpreter(void) {
    if (api.finalizePythonInterpreter) api.finalizePythonInterpreter();
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    return api.setDebugLogging(INNER(c), on, n, categories);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    return api.setupExperiment(INNER(c), toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return api.enterInitializationMode(INNER(c)); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return api.exitInitializationMode(INNER(c)); }
fmi2Status fmi2Terminate(fmi2Component c) { return api.terminate(INNER(c)); }
fmi2Status fmi2Reset(fmi2Component c) {  /* pythonfmu makes a new Python slave */
    pthread_mutex_lock(&load_lock);
    fmi2Status status = api.reset(INNER(c));
    take_slave(c);
    pthread_mutex_unlock(&load_lock);
    return status;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    return get_real(c, vr, n, value);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    return api.getInteger(INNER(c), vr, n, value);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    return api.getBoolean(INNER(c), vr, n, value);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    return api.getString(INNER(c), vr, n, value);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    return set_real(c, vr, n, value);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    return api.setInteger(INNER(c), vr, n, value);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    return api.setBoolean(INNER(c), vr, n, value);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    return api.setString(INNER(c), vr, n, value);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { return api.getFMUstate(INNER(c), state); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { return api.setFMUstate(INNER(c), state); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { return api.freeFMUstate(INNER(c), state); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    return api.serializedFMUstateSize(INNER(c), state, size);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    return api.serializeFMUstate(INNER(c), state, bytes, size);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    return api.deSerializeFMUstate(INNER(c), bytes, size, state);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t nUnknown,
                                        const fmi2ValueReference known[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    return api.getDirectionalDerivative(INNER(c), unknown, nUnknown, known, nKnown, dvKnown, dvUnknown);
}

/* The derivative variables of vr[i] of order[i], or fmi2Error with the culprit logged. */
static fmi2Status map_derivatives(fmi2Component c, const char *function, const Derivatives *table, size_t count,
                                  const char *kind, const fmi2ValueReference vr[], size_t n,
                                  const fmi2Integer order[], fmi2ValueReference mapped[]) {
    for (size_t i = 0; i < n; i++) {
        mapped[i] = derivative_reference(table, count, vr[i], order[i]);
        if (mapped[i] == NO_REFERENCE) {
            char message[512];
            snprintf(message, sizeof message,
                     "%s: %s: value reference %u is not %s with a derivative of order %d (orders 1 to %d of the "
                     "variables listed in resources/derivatives.txt)",
                     ((Instance *)c)->name, function, (unsigned)vr[i], kind, (int)order[i], MAX_ORDER);
            log_message((Instance *)c, fmi2Error, message);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    fmi2ValueReference local[64], *mapped = n <= 64 ? local : malloc(n * sizeof *mapped);
    if (!mapped) return fmi2Error;
    fmi2Status status = map_derivatives(c, "fmi2SetRealInputDerivatives", inputs, input_count, "an input", vr, n,
                                        order, mapped);
    if (status == fmi2OK) status = set_real(c, mapped, n, value);
    if (mapped != local) free(mapped);
    return status;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    fmi2ValueReference local[64], *mapped = n <= 64 ? local : malloc(n * sizeof *mapped);
    if (!mapped) return fmi2Error;
    fmi2Status status = map_derivatives(c, "fmi2GetRealOutputDerivatives", outputs, output_count, "an output", vr,
                                        n, order, mapped);
    if (status == fmi2OK) status = get_real(c, mapped, n, value);
    if (mapped != local) free(mapped);
    return status;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *self = c;
    if (!self->do_step)
        return api.doStep(self->inner, currentCommunicationPoint, communicationStepSize,
                          noSetFMUStatePriorToCurrentPoint);
    int logged = 0;
    fmi2Status status = direct_step(self, currentCommunicationPoint, communicationStepSize, &logged);
    if (logged) status = pass_on_messages(self, status);
    if (status == fmi2Fatal) {
        char message[512];
        snprintf(message, sizeof message, "%s: fmi2DoStep failed at t = %g s: a Python exception in the model "
                 "(logged above); the instance can only be freed", self->name, currentCommunicationPoint);
        log_message(self, fmi2Fatal, message);
        release_slave(self);  /* as pythonfmu releases it */
    }
    return status;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return api.cancelStep(INNER(c)); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    return api.getStatus(INNER(c), s, value);
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *self = c;
    if (self->stepped && s == fmi2LastSuccessfulTime) {
        *value = self->last_successful;
        return fmi2OK;
    }
    return api.getRealStatus(self->inner, s, value);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    return api.getIntegerStatus(INNER(c), s, value);
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *self = c;
    if (self->stepped && s == fmi2Terminated) {
        *value = self->terminated;
        return fmi2OK;
    }
    return api.getBooleanStatus(self->inner, s, value);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    return api.getStringStatus(INNER(c), s, value);
}
