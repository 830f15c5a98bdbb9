/*
 * The calls of every communication step, made straight into the model's Python (front.h).
 *
 * fmi2GetReal, fmi2SetReal, the two derivative functions and fmi2DoStep go to the model's Python
 * through the Python C API, which spares pythonfmu's per-call work (about 1 us of 2): a get or set
 * to a function the model prepared for that call site (prepared_reader; a set into the dictionary
 * and keys that prepared_writer gives, without a Python frame), a step to its step_for_front (its
 * do_step, which also gives back the outputs' mode and state).
 * Whatever is not plain goes the way pythonfmu goes: a get or set that raised is cleared and
 * repeated through the export library, which reports it as pythonfmu does (fmi2Fatal, its
 * message logged); a step that raised is fmi2Fatal; do_step returning False is fmi2Discard with
 * fmi2Terminated true. SUSPENSION_FMU_DIRECT=0 sends every call through the export library (for
 * comparison).
 *
 * Where the model's outputs are, in its current mode, an affine map of its state and inputs (a linear
 * plant in contact, a linear law, a lag inside its limits; a road, whose outputs at the step's end are
 * the state of an identity map), the model hands the map over once per mode
 * (output_map: the rows of every output on z = [state, inputs, 1]), and the calls of a step enter no
 * Python while it holds: a get of mapped outputs is answered from z, a set of mapped inputs goes into
 * z, and where the model's step is affine too (step_map: its rows on z, and the guard of its mode,
 * as the lag's "no limit within reach") fmi2DoStep steps z's state in C. The model's Python catches
 * up (resume_from_front) before it next runs: a get or set the map does not serve, a step it does not
 * take (the guard fails: the model steps, and says its mode), any other FMI call. A new mode, a
 * restored FMU state, a reset have the map asked for again. A non-finite z goes to the model, which
 * says what is wrong. The sums are compensated: the results differ from the model's own evaluation
 * in rounding only (tests/test_output_map.py: within 1e-12 of each output's peak).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/syscall.h>
#include <sys/types.h>
#include <unistd.h>

#include "front.h"

/* The Python C API, from the process (the host's Python, or the one loaded here). */
typedef void PyObject;
static struct {
    int (*GILState_Ensure)(void);
    void (*GILState_Release)(int);
    PyObject *(*List_New)(ssize_t);
    PyObject *(*Tuple_New)(ssize_t);
    int (*Tuple_SetItem)(PyObject *, ssize_t, PyObject *);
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
    int (*Err_ExceptionMatches)(PyObject *);
    void (*Err_SetInterrupt)(void);
    void (*Err_SetNone)(PyObject *);
    int (*AddPendingCall)(int (*)(void *), void *);
    void (*Err_Fetch)(PyObject **, PyObject **, PyObject **);
    void (*(*OS_getsig)(int))(int);
    void (*Err_Restore)(PyObject *, PyObject *, PyObject *);
    PyObject **KeyboardInterrupt, **SystemExit; /* the variables PyExc_KeyboardInterrupt, PyExc_SystemExit */
    void (*DecRef)(PyObject *);
    PyObject *None, *True;
    int ready;   /* the C API is here: what give_back needs */
    int direct;  /* and the direct calls are made */
} py;
static char runtime_module[512];  /* <package>.fmu_runtime.fmi_slave of this FMU */

static int pending(Instance *self);
static void clear_map(OutputMap *map, int wanted);

/* Whether the host's Python handles SIGINT (its handler installed): only then does PyErr_SetInterrupt
   raise KeyboardInterrupt in it; a process started in the background of a shell ignores SIGINT. */
static int sigint_is_pythons(void) {
    void (*handler)(int) = py.OS_getsig(SIGINT);
    return handler != SIG_IGN && handler != SIG_DFL;
}

#define PY(member, symbol) if (!(*(void **)&py.member = dlsym(RTLD_DEFAULT, symbol))) return;

/* The C API, for give_back in every case and for the direct calls unless SUSPENSION_FMU_DIRECT=0
   (without all of it, every call goes through the export library). */
void load_python_api(const char *resources) {
    PY(GILState_Ensure, "PyGILState_Ensure") PY(GILState_Release, "PyGILState_Release")
    PY(List_New, "PyList_New") PY(List_SetItem, "PyList_SetItem") PY(List_GetItem, "PyList_GetItem")
    PY(List_Size, "PyList_Size") PY(Tuple_New, "PyTuple_New") PY(Tuple_SetItem, "PyTuple_SetItem") PY(Long_FromUnsignedLong, "PyLong_FromUnsignedLong")
    PY(Tuple_GetItem, "PyTuple_GetItem") PY(Tuple_Size, "PyTuple_Size") PY(Object_CallMethod, "PyObject_CallMethod")
    PY(Object_IsTrue, "PyObject_IsTrue")
    PY(Float_FromDouble, "PyFloat_FromDouble") PY(Float_AsDouble, "PyFloat_AsDouble")
    PY(Object_CallFunctionObjArgs, "PyObject_CallFunctionObjArgs")
    PY(Object_GetAttrString, "PyObject_GetAttrString")
    PY(Import_ImportModule, "PyImport_ImportModule") PY(Err_Occurred, "PyErr_Occurred") PY(Err_Clear, "PyErr_Clear")
    PY(Err_ExceptionMatches, "PyErr_ExceptionMatches") PY(Err_SetInterrupt, "PyErr_SetInterrupt")
    PY(Err_SetNone, "PyErr_SetNone") PY(AddPendingCall, "Py_AddPendingCall")
    PY(Err_Fetch, "PyErr_Fetch") PY(Err_Restore, "PyErr_Restore") PY(OS_getsig, "PyOS_getsig")
    PY(KeyboardInterrupt, "PyExc_KeyboardInterrupt") PY(SystemExit, "PyExc_SystemExit")
    PY(Dict_SetItem, "PyDict_SetItem") PY(Object_SetAttr, "PyObject_SetAttr")
    PY(Unicode_InternFromString, "PyUnicode_InternFromString")
    PY(DecRef, "Py_DecRef") PY(None, "_Py_NoneStruct") PY(True, "_Py_TrueStruct")
    py.ready = 1;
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
    py.direct = 1;
}

static void forget_prepared(Prepared *prepared, int *count) {
    for (int i = 0; i < *count; i++) {
        if (prepared[i].call) py.DecRef(prepared[i].call);
        free(prepared[i].vr);
        prepared[i].vr = NULL;
    }
    *count = 0;
}

void release_slave(Instance *self) {
    clear_map(&self->map, 0);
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
void take_slave(Instance *self) {
    release_slave(self);
    if (!py.direct) return;
    int gil = py.GILState_Ensure();
    PyObject *module = py.Import_ImportModule(runtime_module);
    PyObject *slave = module ? py.Object_CallMethod(module, "take_latest", NULL) : NULL;
    if (slave && slave != py.None) {
        self->slave = slave;
        slave = NULL;  /* kept */
        self->get_real = py.Object_GetAttrString(self->slave, "get_real");
        self->set_real = py.Object_GetAttrString(self->slave, "set_real");
        self->do_step = py.Object_GetAttrString(self->slave, "step_for_front");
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
    pending(self);
    if (slave) py.DecRef(slave);
    if (module) py.DecRef(module);
    py.GILState_Release(gil);
    give_back(self);  /* an interrupt during the taking: the host's, at once */
}

static PyObject *reference_list(const fmi2ValueReference vr[], size_t n) {
    PyObject *list = py.List_New((ssize_t)n);
    for (size_t i = 0; list && i < n; i++) py.List_SetItem(list, (ssize_t)i, py.Long_FromUnsignedLong(vr[i]));
    return list;
}

/* After a Python call of the model, with the GIL held: 0 if nothing is pending; INTERRUPTED if the
   host's Python is to stop: a KeyboardInterrupt (Ctrl-C raises it in the host's main thread,
   where the model runs) or a SystemExit, kept for give_back; -1, the error cleared, if it is the
   model's own (which the export library then reports); in a Python an FMU started, every exception
   is the model's. */
static int pending(Instance *self) {
    if (!py.Err_Occurred()) return 0;
    if (!python_is_the_hosts()) {  /* a C host: the model's own failure, whatever it raised */
        py.Err_Clear();
        return -1;
    }
    /* Ctrl-C comes back as the signal it was where the host's Python handles SIGINT; elsewhere (a
       process that ignores it, or an interrupt raised by code) the exception itself is kept */
    if (py.Err_ExceptionMatches(*py.KeyboardInterrupt) && sigint_is_pythons()) {
        py.Err_Clear();
        self->host_exit = HOST_INTERRUPT;
        return INTERRUPTED;
    }
    if (py.Err_ExceptionMatches(*py.KeyboardInterrupt) || py.Err_ExceptionMatches(*py.SystemExit)) {
        if (self->host_exit) py.Err_Clear();  /* one kept is enough */
        else py.Err_Fetch(&self->exit[0], &self->exit[1], &self->exit[2]);
        self->host_exit = self->host_exit ? self->host_exit : HOST_EXIT;
        return INTERRUPTED;
    }
    py.Err_Clear();
    return -1;
}

/* An exception for the host's main thread to raise (type NULL: a KeyboardInterrupt). */
typedef struct { PyObject *type, *value, *traceback; } Raised;

/* Run by the host's Python in its main thread, from its evaluation loop, as a signal's handler
   is: the exception raised there, in the host's own code. */
static int raise_in_host(void *argument) {
    Raised *raised = argument;
    if (raised->type) py.Err_Restore(raised->type, raised->value, raised->traceback);
    else py.Err_SetNone(*py.KeyboardInterrupt);
    free(raised);
    return -1;
}

/* What pending kept goes back to the host, once the front has said why the call ended (its logger
   may be the host's Python, which must not meet the exception first), so that it surfaces in the
   host's own code as soon as the FMI call returns. The interrupt is raised again as the signal it
   was where the host's Python handles SIGINT. Elsewhere (SIGINT ignored, a KeyboardInterrupt raised
   by code, a SystemExit) the exception is raised by the host's Python as its next bytecode runs,
   as a signal would be (Py_AddPendingCall): an exception merely left set would be lost in a host
   that calls through ctypes.CDLL (fmpy), which does not look for one. Pending calls run in the main
   thread only: in another thread, or without one, the exception is restored in place. An
   interrupt that only pythonfmu's message told of (relay: the export library cleared it) is a new
   KeyboardInterrupt. Neither is ever swallowed. Nothing to give back: nothing done. */
void give_back(Instance *self) {
    int kind = self->host_exit;
    self->host_exit = 0;
    if (!kind || !py.ready) return;  /* without the C API of a Python there is none to give back to */
    if (kind == HOST_INTERRUPT && sigint_is_pythons()) {
        py.Err_SetInterrupt();
        return;
    }
    Raised *raised = malloc(sizeof *raised);
    if (raised) {
        raised->type = kind == HOST_EXIT ? self->exit[0] : NULL;
        raised->value = kind == HOST_EXIT ? self->exit[1] : NULL;
        raised->traceback = kind == HOST_EXIT ? self->exit[2] : NULL;
    }
    if (raised && syscall(SYS_gettid) == getpid() && py.AddPendingCall(raise_in_host, raised) == 0) {
        self->exit[0] = self->exit[1] = self->exit[2] = NULL;
        return;
    }
    free(raised);
    int gil = py.GILState_Ensure();
    if (kind == HOST_EXIT) py.Err_Restore(self->exit[0], self->exit[1], self->exit[2]);
    else py.Err_SetNone(*py.KeyboardInterrupt);
    py.GILState_Release(gil);
    self->exit[0] = self->exit[1] = self->exit[2] = NULL;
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
    if (pending(self) == INTERRUPTED) {  /* asked again at the next call */
        if (call) py.DecRef(call);
        free(copy);
        return NULL;
    }
    if (call == py.None) { py.DecRef(call); call = NULL; }
    Prepared *site = &sites[(*count)++];
    site->n = n;
    site->vr = memcpy(copy, vr, n * sizeof *vr);
    site->call = call;
    return call;
}

/* The end of a direct call: its status, or what pending found (INTERRUPTED also for an interrupt
   kept by a call of the model's before this one's), whether the model logged, the GIL given back. */
static int finished(Instance *self, int status, int *logged, int gil) {
    int raised = pending(self);
    if (raised) status = raised;
    if (self->host_exit) status = INTERRUPTED;
    *logged = py.List_Size(self->log_queue) > 0;
    py.GILState_Release(gil);
    return status;
}

/* -- the outputs' affine map ------------------------------------------------------------------- */

static void free_rows(Rows *rows) {
    free(rows->start);
    free(rows->column);
    free(rows->value);
    memset(rows, 0, sizeof *rows);
}

/* rows x width coefficients from a tuple of floats (GIL held), their nonzeros kept: 0, or -1 (none kept). */
static int read_rows(Rows *rows, PyObject *tuple, size_t count, size_t width) {
    free_rows(rows);
    if (py.Tuple_Size(tuple) != (ssize_t)(count * width)) return -1;
    size_t nonzero = 0;
    for (ssize_t k = 0; k < (ssize_t)(count * width); k++) nonzero += py.Float_AsDouble(py.Tuple_GetItem(tuple, k)) != 0.0;
    rows->start = malloc((count + 1) * sizeof *rows->start);
    rows->column = malloc((nonzero ? nonzero : 1) * sizeof *rows->column);
    rows->value = malloc((nonzero ? nonzero : 1) * sizeof *rows->value);
    if (!rows->start || !rows->column || !rows->value || py.Err_Occurred()) {
        free_rows(rows);
        return -1;
    }
    size_t at = 0;
    for (size_t i = 0; i < count; i++) {
        rows->start[i] = at;
        for (size_t j = 0; j < width; j++) {
            double value = py.Float_AsDouble(py.Tuple_GetItem(tuple, (ssize_t)(i * width + j)));
            if (value != 0.0) {
                rows->column[at] = (unsigned)j;
                rows->value[at++] = value;
            }
        }
    }
    rows->start[count] = at;
    rows->rows = count;
    return 0;
}

static void clear_map(OutputMap *map, int wanted) {
    free(map->z);
    free(map->input_at);
    free(map->output_at);
    free_rows(&map->rows);
    free_rows(&map->step_rows);
    free_rows(&map->guard_rows);
    memset(map, 0, sizeof *map);
    map->wanted = wanted;
}

static PyObject *doubles(const double *values, size_t n) {
    PyObject *tuple = py.Tuple_New((ssize_t)n);
    for (size_t j = 0; tuple && j < n; j++) py.Tuple_SetItem(tuple, (ssize_t)j, py.Float_FromDouble(values[j]));
    return tuple;
}

/* GIL held: the model takes the state and time the front stepped to, and the inputs set in z only
   (resume_from_front; None for what is not behind). */
static void catch_up_held(Instance *self) {
    OutputMap *map = &self->map;
    if (!map->behind && !map->inputs_behind) return;
    PyObject *state = map->behind ? doubles(map->z, map->states) : NULL;
    PyObject *time = map->behind ? py.Float_FromDouble(map->time) : NULL;
    PyObject *inputs = map->inputs_behind ? doubles(map->z + map->states, map->inputs) : NULL;
    PyObject *result = py.Object_CallMethod(self->slave, "resume_from_front", "(OOO)", state ? state : py.None,
                                            time ? time : py.None, inputs ? inputs : py.None);
    map->behind = map->inputs_behind = 0;
    if (result) py.DecRef(result);
    if (state) py.DecRef(state);
    if (time) py.DecRef(time);
    if (inputs) py.DecRef(inputs);
    pending(self);  /* the host's interrupt, kept for the call's end; a failure of the model's is logged */
}

void catch_up(Instance *self) {
    if ((!self->map.behind && !self->map.inputs_behind) || !self->slave) return;
    int gil = py.GILState_Ensure();
    catch_up_held(self);
    py.GILState_Release(gil);
}

void forget_map(Instance *self, int wanted) {
    catch_up(self);
    clear_map(&self->map, wanted);
}

static int as_doubles(PyObject *tuple, size_t n, double *into) {
    if (!tuple || py.Tuple_Size(tuple) != (ssize_t)n) return -1;
    for (size_t i = 0; i < n; i++) into[i] = py.Float_AsDouble(py.Tuple_GetItem(tuple, (ssize_t)i));
    return py.Err_Occurred() ? -1 : 0;
}

/* An index table by value reference: table[vr[i]] = i. */
static int *indexed(PyObject *references, size_t n, size_t size) {
    int *table = malloc(size * sizeof *table);
    for (size_t i = 0; table && i < size; i++) table[i] = -1;
    for (size_t i = 0; table && i < n; i++)
        table[(size_t)py.Float_AsDouble(py.Tuple_GetItem(references, (ssize_t)i))] = (int)i;
    return table;
}

static size_t largest_reference(PyObject *references) {
    size_t largest = 0;
    for (ssize_t i = 0; i < py.Tuple_Size(references); i++) {
        double vr = py.Float_AsDouble(py.Tuple_GetItem(references, i));
        if (vr > (double)largest) largest = (size_t)vr;
    }
    return largest;
}

/* The model's map of its current mode (GIL held): (mode, state, input references, input values,
   output references, rows), or None. A malformed one is taken as none. */
static void fetch_map(Instance *self) {
    catch_up_held(self);
    clear_map(&self->map, 0);
    PyObject *answer = py.Object_CallMethod(self->slave, "output_map", NULL);
    OutputMap *map = &self->map;
    if (answer && answer != py.None && py.Tuple_Size(answer) == 6) {
        PyObject *state = py.Tuple_GetItem(answer, 1), *inputs = py.Tuple_GetItem(answer, 2);
        PyObject *values = py.Tuple_GetItem(answer, 3), *outputs = py.Tuple_GetItem(answer, 4);
        PyObject *rows = py.Tuple_GetItem(answer, 5);
        map->mode = (long)py.Float_AsDouble(py.Tuple_GetItem(answer, 0));
        map->states = (size_t)py.Tuple_Size(state);
        map->inputs = (size_t)py.Tuple_Size(inputs);
        map->outputs = (size_t)py.Tuple_Size(outputs);
        map->width = map->states + map->inputs + 1;
        size_t in = largest_reference(inputs), out = largest_reference(outputs);
        map->references = (in > out ? in : out) + 1;
        map->z = malloc(map->width * sizeof *map->z);
        map->input_at = indexed(inputs, map->inputs, map->references);
        map->output_at = indexed(outputs, map->outputs, map->references);
        int whole = map->z && map->input_at && map->output_at && !py.Err_Occurred() &&
                    py.Tuple_Size(values) == (ssize_t)map->inputs &&
                    !as_doubles(state, map->states, map->z) &&
                    !as_doubles(values, map->inputs, map->z + map->states) &&
                    !read_rows(&map->rows, rows, map->outputs, map->width);
        if (whole) {
            map->z[map->width - 1] = 1.0;
            map->active = 1;
        } else {
            clear_map(map, 0);
        }
    }
    if (answer) py.DecRef(answer);
}

/* The model's step map for step size h (GIL held, the model caught up): (rows, guard rows, bound),
   or None (its Python steps). Asked once per mode and step size. */
static void fetch_step(Instance *self, double h) {
    OutputMap *map = &self->map;
    free_rows(&map->step_rows);
    free_rows(&map->guard_rows);
    map->steps = 0;
    map->step_known = 1;
    map->step_size = h;
    PyObject *size = py.Float_FromDouble(h);
    PyObject *answer = size ? py.Object_CallMethod(self->slave, "step_map", "(O)", size) : NULL;
    if (answer && answer != py.None && py.Tuple_Size(answer) == 3) {
        PyObject *guards = py.Tuple_GetItem(answer, 1);
        map->bound = py.Float_AsDouble(py.Tuple_GetItem(answer, 2));
        map->steps = !py.Err_Occurred() &&
                     !read_rows(&map->step_rows, py.Tuple_GetItem(answer, 0), map->states, map->width) &&
                     !read_rows(&map->guard_rows, guards, (size_t)py.Tuple_Size(guards) / map->width, map->width);
    }
    if (answer) py.DecRef(answer);
    if (size) py.DecRef(size);
}

/* Row i of rows . z, the products summed with Neumaier's compensation: the sums of a plant's derivative
   outputs cancel much (stiff coefficients on a small state), and the model's own evaluation rounds once
   a term. */
static double dot(const Rows *rows, size_t i, const double *z) {
    double sum = 0.0, lost = 0.0;
    for (size_t k = rows->start[i]; k < rows->start[i + 1]; k++) {
        double term = rows->value[k] * z[rows->column[k]], next = sum + term;
        lost += fabs(sum) >= fabs(term) ? (sum - next) + term : (term - next) + sum;
        sum = next;
    }
    return sum + lost;
}

static int all_finite(const double *z, size_t width) {
    for (size_t j = 0; j < width; j++)
        if (!isfinite(z[j])) return 0;
    return 1;
}

/* A step of h from t in C, where the map has the step of h and its guard holds: 1, else 0. */
static int mapped_step_in_c(Instance *self, double t, double h) {
    OutputMap *map = &self->map;
    if (!map->active || !map->steps || map->step_size != h || !all_finite(map->z, map->width)) return 0;
    double reach = 0.0, next[64];
    if (map->states > sizeof next / sizeof *next) return 0;
    for (size_t i = 0; i < map->guard_rows.rows; i++) reach += fabs(dot(&map->guard_rows, i, map->z));
    if (!(reach < map->bound)) return 0;
    for (size_t i = 0; i < map->states; i++) next[i] = dot(&map->step_rows, i, map->z);
    memcpy(map->z, next, map->states * sizeof *next);
    map->behind = 1;
    map->time = t + h;
    return 1;
}

/* The outputs vr from the map, if it holds and has every one of them: 1 (value written), else 0. */
static int mapped_get(Instance *self, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    const OutputMap *map = &self->map;
    if (!map->active) return 0;
    for (size_t i = 0; i < n; i++)
        if (vr[i] >= map->references || map->output_at[vr[i]] < 0) return 0;
    if (!all_finite(map->z, map->width)) return 0;  /* the model says what is wrong */
    for (size_t i = 0; i < n; i++) value[i] = dot(&map->rows, (size_t)map->output_at[vr[i]], map->z);
    return 1;
}

/* The inputs vr into z alone, if the map holds and has every one of them (the model takes them when
   it next runs): 1, else 0. */
static int mapped_set(Instance *self, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    OutputMap *map = &self->map;
    if (!map->active) return 0;
    for (size_t i = 0; i < n; i++)
        if (vr[i] >= map->references || map->input_at[vr[i]] < 0) return 0;
    for (size_t i = 0; i < n; i++) map->z[map->states + (size_t)map->input_at[vr[i]]] = value[i];
    map->inputs_behind = 1;
    return 1;
}

/* What step_for_front gave back besides False: True (no map now) or (mode, *state). */
static void mapped_step(Instance *self, PyObject *result) {
    OutputMap *map = &self->map;
    if (result == py.True || py.Tuple_Size(result) < 1) {  /* True: the outputs are not affine now */
        forget_map(self, 0);
        return;
    }
    long mode = (long)py.Float_AsDouble(py.Tuple_GetItem(result, 0));
    if (!map->active || mode != map->mode || py.Tuple_Size(result) != (ssize_t)map->states + 1) {
        forget_map(self, 1);
        return;
    }
    for (size_t j = 0; j < map->states; j++)
        map->z[j] = py.Float_AsDouble(py.Tuple_GetItem(result, (ssize_t)j + 1));
    if (py.Err_Occurred()) {
        py.Err_Clear();
        forget_map(self, 1);
    }
}

/* The outputs vr in Python; -1 (nothing written, no error left) when it did not go plainly. */
int direct_get(Instance *self, const fmi2ValueReference vr[], size_t n, fmi2Real value[], int *logged) {
    if (mapped_get(self, vr, n, value)) {
        *logged = 0;
        return 0;
    }
    int gil = py.GILState_Ensure(), status = -1;
    if (self->map.wanted) {
        fetch_map(self);
        if (pending(self) == INTERRUPTED) return finished(self, status, logged, gil);
        if (mapped_get(self, vr, n, value)) return finished(self, 0, logged, gil);
    }
    catch_up_held(self);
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
    return finished(self, status, logged, gil);
}

/* The inputs vr in Python: into the dictionary the model's prepared_writer gave for them, under its
   keys, the model's output cache then cleared (no Python frame: these are most of a step's calls);
   without a prepared writer, through the model's set_real. */
int direct_set(Instance *self, const fmi2ValueReference vr[], size_t n, const fmi2Real value[], int *logged) {
    if (mapped_set(self, vr, n, value)) {
        *logged = 0;
        return 0;
    }
    if (self->map.active) forget_map(self, 1);  /* not all the map's inputs: the model's own answers next */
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
        catch_up_held(self);
        PyObject *values = py.List_New((ssize_t)n), *references = values ? reference_list(vr, n) : NULL;
        for (size_t i = 0; references && i < n; i++)
            py.List_SetItem(values, (ssize_t)i, py.Float_FromDouble(value[i]));
        PyObject *result = references ? py.Object_CallFunctionObjArgs(self->set_real, references, values, NULL) : NULL;
        if (result) { status = 0; py.DecRef(result); }
        if (references) py.DecRef(references);
        if (values) py.DecRef(values);
    }
    return finished(self, status, logged, gil);
}

/* step_for_front(t, h) in Python, as pythonfmu's fmi2DoStep: True (or the mode and state for the
   outputs' map) is fmi2OK, False fmi2Discard with
   fmi2Terminated; an exception (which the model has logged) fmi2Fatal; the host's interrupt
   (see pending) fmi2Error. */
fmi2Status direct_step(Instance *self, fmi2Real time, fmi2Real step, int *logged) {
    OutputMap *map = &self->map;
    if (map->wanted || (map->active && !(map->step_known && map->step_size == step))) {
        int gil = py.GILState_Ensure(), raised = 0;
        if (map->wanted) {
            fetch_map(self);
            raised = pending(self);
        }
        if (raised != INTERRUPTED && map->active) {
            fetch_step(self, step);
            raised = pending(self);
        }
        py.GILState_Release(gil);
        if (raised == INTERRUPTED || self->host_exit) return fmi2Error;  /* the host's interrupt, at once */
    }
    if (mapped_step_in_c(self, time, step)) {
        *logged = 0;
        self->stepped = 1;
        self->last_successful = time + step;
        return fmi2OK;
    }
    int gil = py.GILState_Ensure();
    catch_up_held(self);
    PyObject *start = py.Float_FromDouble(time), *size = py.Float_FromDouble(step);
    PyObject *result = start && size ? py.Object_CallFunctionObjArgs(self->do_step, start, size, NULL) : NULL;
    int done = result ? py.Object_IsTrue(result) : -1;
    if (done == 1) mapped_step(self, result);
    else forget_map(self, 0);
    if (result) py.DecRef(result);
    if (start) py.DecRef(start);
    if (size) py.DecRef(size);
    done = finished(self, done, logged, gil);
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
    return done == INTERRUPTED ? fmi2Error : fmi2Fatal;
}
