/*
 * A Python in the process, for an FMU of the project (front.h): where the front library finds one.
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
 *   modules (math, numpy) see its symbols, and initialised without signal handlers, with
 *   PYTHONHOME set to its home (never the compiled-in prefix, which names the build machine).
 * - One process runs one Python: the first FMU that needs one starts it, and every later FMU runs
 *   in it, whichever was loaded first. A standalone FMU that finds a Python running puts the
 *   packages it carries at the end of that Python's path (sys.path), when the running Python is of
 *   its own minor version (binary packages are built for one); a Python of another minor version
 *   that another FMU started is refused with fmi2Error naming both; the host's own Python of
 *   another minor version runs the FMU with the host's packages, as it runs the default FMUs.
 * - No usable interpreter makes fmi2Instantiate log every candidate tried, why each failed and
 *   the ways out, with status fmi2Fatal, and return NULL: the host is never brought down.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "front.h"

#define OVERRIDE_VARIABLE "SUSPENSION_FMU_PYTHON"
#define STARTED_BY "_suspension_runtime" /* sys.<this>: which FMU started the running Python, and from where */

extern char **environ;

typedef struct {
    char executable[PATH_MAX];
    char library[PATH_MAX];
    char home[PATH_MAX];
    char path[16384];
    char version[32];
    char missing[1024];
} Interpreter;

static const char *resources;  /* the FMU's resources folder */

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
    copy_text(list[count].label, sizeof list[count].label, label);
    copy_text(list[count].executable, sizeof list[count].executable, executable);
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
        if (minor < 0) copy_text(name, sizeof name, "python3");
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
                copy_text(chosen.executable, sizeof chosen.executable, list[i].executable);
            } else if (used < sizeof failure)
                used += (size_t)snprintf(failure + used, sizeof failure - used, "%s (%s): %s; ", list[i].label,
                                         list[i].executable, reason);
        }
        if (!found && used < sizeof failure) snprintf(failure + used, sizeof failure - used, "%s", advice());
    }
    if (!found) {
        copy_text(error, size, failure);
        return -1;
    }
    *python = chosen;
    return 0;
}

/* The Python a standalone FMU carries (resources/python/runtime.txt, paths relative to its folder):
   1 and *python filled if there, with (`load`) the libraries it needs beyond glibc loaded
   (libraries.txt, dependencies first: the dynamic loader then finds them by their SONAME); 0 if
   the FMU carries none; -1 with the reason if it cannot be loaded. */
static int bundled_runtime(Interpreter *python, char *error, size_t size, int load) {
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
    copy_text(python->version, sizeof python->version, relative.version);
    if (!load) return 1;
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

/* The Python C API a running interpreter is asked through (with the GIL taken). */
typedef void PyObject;
typedef struct {
    int (*ensure)(void);
    void (*release)(int);
    PyObject *(*get)(const char *);              /* PySys_GetObject: borrowed */
    int (*set)(const char *, PyObject *);        /* PySys_SetObject */
    PyObject *(*decode)(const char *);           /* PyUnicode_DecodeFSDefault */
    const char *(*utf8)(PyObject *);             /* PyUnicode_AsUTF8 */
    int (*contains)(PyObject *, PyObject *);     /* PySequence_Contains */
    int (*append)(PyObject *, PyObject *);       /* PyList_Append */
    void (*decref)(PyObject *);
    const char *(*version)(void);                /* Py_GetVersion */
    void (*clear)(void);                         /* PyErr_Clear */
} RunningApi;

static int running_api(void *library, RunningApi *api) {
#define TAKE(member, symbol) if (!(*(void **)&api->member = dlsym(library, symbol))) return -1;
    TAKE(ensure, "PyGILState_Ensure") TAKE(release, "PyGILState_Release") TAKE(get, "PySys_GetObject")
    TAKE(set, "PySys_SetObject") TAKE(decode, "PyUnicode_DecodeFSDefault") TAKE(utf8, "PyUnicode_AsUTF8")
    TAKE(contains, "PySequence_Contains") TAKE(append, "PyList_Append") TAKE(decref, "Py_DecRef")
    TAKE(version, "Py_GetVersion") TAKE(clear, "PyErr_Clear")
#undef TAKE
    return 0;
}

/* "3.11" of "3.11.7 (main, ...)". */
static void minor_version(const char *text, char *version, size_t size) {
    int major = 0, minor = 0;
    if (sscanf(text ? text : "", "%d.%d", &major, &minor) == 2) snprintf(version, size, "%d.%d", major, minor);
    else copy_text(version, size, "unknown");
}

/* Whether the Python in the process is the host's own (joined, no FMU started it): only then is
   there host code for a KeyboardInterrupt or SystemExit to reach (direct.c's give_back). */
static int hosts_python = 1;

int python_is_the_hosts(void) { return hosts_python; }

/* Python runs already (the host's, or one another FMU started): what this FMU carries, if it is a
   standalone FMU, at the end of sys.path; refused when another FMU started a Python of another
   minor version (see the file's description). */
static fmi2Status join_running(Interpreter *carried, int carries, char *error, size_t size) {
    RunningApi api;
    if (running_api(RTLD_DEFAULT, &api)) return fmi2OK;  /* not a CPython we can ask: run as before */
    char running[32];
    minor_version(api.version(), running, sizeof running);
    fmi2Status status = fmi2OK;
    int gil = api.ensure();
    PyObject *marker = api.get(STARTED_BY);
    const char *started = marker ? api.utf8(marker) : NULL;
    hosts_python = !started;
    if (carries && !strcmp(running, carried->version)) {
        PyObject *path = api.get("path"), *entry = api.decode(carried->path);
        if (path && entry && api.contains(path, entry) == 0) api.append(path, entry);
        if (entry) api.decref(entry);
    } else if (carries && started) {
        snprintf(error, size, "this FMU carries Python %s (%s/python), but the process runs Python %s already, %s; "
                 "one process runs one Python, and the packages an FMU carries are built for its own minor version: "
                 "load standalone FMUs built by one Python together (suspension build --standalone with the same "
                 "interpreter)", carried->version, resources, running, started);
        status = fmi2Error;
    }
    api.clear();  /* nothing asked here leaves an exception pending in the host's interpreter */
    api.release(gil);
    return status;
}

/* After this FMU started Python: which FMU did, and from where, for the FMUs loaded after it. */
static void mark_started(void *library, const Interpreter *python, int carried) {
    RunningApi api;
    if (running_api(library, &api)) return;
    char text[PATH_MAX * 2 + 128];
    if (carried) snprintf(text, sizeof text, "the Python %s carried by the standalone FMU at %s", python->version,
                          resources);
    else snprintf(text, sizeof text, "the Python %s of %s, started by the FMU at %s", python->version,
                  python->executable, resources);
    int gil = api.ensure();
    PyObject *value = api.decode(text);
    if (value) {
        api.set(STARTED_BY, value);
        api.decref(value);
    }
    api.release(gil);
}

/* Start the interpreter `python` in this process (loaded with RTLD_GLOBAL). */
static fmi2Status start_python(const Interpreter *python, int carried, char *error, size_t size) {
    char source[PATH_MAX + 16];
    snprintf(source, sizeof source, "of %s", python->executable);
    void *library = dlopen(python->library, RTLD_NOW | RTLD_GLOBAL);
    if (!library) {
        snprintf(error, size, "cannot load %s, the Python %s %s: %s. %s", python->library, python->version, source,
                 dlerror(), advice());
        return fmi2Fatal;
    }
    int (*is_initialized)(void) = (int (*)(void))dlsym(library, "Py_IsInitialized");
    void (*initialize)(int) = (void (*)(int))dlsym(library, "Py_InitializeEx");
    void *(*save_thread)(void) = (void *(*)(void))dlsym(library, "PyEval_SaveThread");
    int (*run_string)(const char *) = (int (*)(const char *))dlsym(library, "PyRun_SimpleString");
    if (!is_initialized || !initialize || !save_thread || !run_string) {
        snprintf(error, size, "%s is not a Python runtime library (no Py_InitializeEx). %s", python->library, advice());
        return fmi2Fatal;
    }
    if (is_initialized()) return fmi2OK;
    hosts_python = 0;
    /* Python reads its home and module path from the environment when it starts; the host's
       environment is restored right after. No signal handlers: they are the host's. */
    char *old_home = getenv("PYTHONHOME") ? strdup(getenv("PYTHONHOME")) : NULL;
    char *old_path = getenv("PYTHONPATH") ? strdup(getenv("PYTHONPATH")) : NULL;
    char *old_user = getenv("PYTHONNOUSERSITE") ? strdup(getenv("PYTHONNOUSERSITE")) : NULL;
    setenv("PYTHONHOME", python->home, 1);
    if (python->path[0]) setenv("PYTHONPATH", python->path, 1);
    if (carried) setenv("PYTHONNOUSERSITE", "1", 1);  /* the user's packages must not stand in for the FMU's */
    initialize(0);
    if (old_home) setenv("PYTHONHOME", old_home, 1); else unsetenv("PYTHONHOME");
    if (old_path) setenv("PYTHONPATH", old_path, 1); else unsetenv("PYTHONPATH");
    if (old_user) setenv("PYTHONNOUSERSITE", old_user, 1); else unsetenv("PYTHONNOUSERSITE");
    free(old_home);
    free(old_path);
    free(old_user);
    if (!is_initialized()) {
        snprintf(error, size, "the Python %s %s (%s) did not start. %s", python->version, source, python->library,
                 advice());
        return fmi2Fatal;
    }
    run_string("import sys\nif not getattr(sys, 'argv', None):\n    sys.argv = ['']\n");
    save_thread();  /* every FMI call takes the GIL for itself (pythonfmu's PyGILState_Ensure) */
    mark_started(library, python, carried);
    return fmi2OK;
}

/* Python in the process: the host's or one another FMU started (joined), the one a standalone FMU
   carries, or the first interpreter of the machine that can run the FMU (find_interpreter). */
fmi2Status ensure_python(const char *folder, char *error, size_t size) {
    resources = folder;
    Interpreter python;
    int carried = bundled_runtime(&python, error, size, 0);
    if (carried < 0) return fmi2Fatal;
    int (*is_initialized)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (is_initialized && is_initialized()) return join_running(&python, carried, error, size);
    if (carried && bundled_runtime(&python, error, size, 1) < 0) return fmi2Fatal;
    if (!carried && find_interpreter(&python, error, size)) return fmi2Fatal;
    return start_python(&python, carried, error, size);
}
