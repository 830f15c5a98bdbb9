/*
 * The binary of ActiveSuspensionSystem.fmu: the whole system as one FMI 2.0 co-simulation FMU.
 *
 * It carries the component FMUs, unpacked, under resources/fmus/, and for every configuration
 * and coupling scheme a plan (resources/plans/<configuration>/<coupling>.txt, written by the
 * build from the master's own schedule, cosim/export/system_plan.py). When the FMU leaves
 * initialization mode it loads the configuration's FMUs as any C host does (dlopen with
 * RTLD_LOCAL: their front libraries find a Python as they do in a bare C host), sets the plan's
 * parameters and those the host set on it (instance.variable), and initialises them as the master
 * does. A communication step of the host is done as whole inner steps (innerStepSize) by the
 * compiled step engine (cosim/runtime/engine.c): the master's calls, in the master's order, on the
 * master's row. The road is the RoadProfile FMU, or (road.source = external) the input road.input,
 * taken over the communication step as its Taylor polynomial when the host sets its derivatives
 * (fmi2SetRealInputDerivatives), held when it does not.
 *
 * A failure of an inner FMU (a status above fmi2Warning, or an error it logged) makes the call
 * return fmi2Error, with the inner component, its call and the time in the log; the inner FMUs'
 * own messages reach the host's logger prefixed by their instance names.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "engine.h"

#define MAX_INNER 8
#define LINE 65536

typedef struct System System;

typedef struct {
    char name[64], folder[PATH_MAX], identifier[128], guid[128];
    void *library;
    fmi2Component component;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2GetRealTYPE *getReal;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2GetRealOutputDerivativesTYPE *getRealOutputDerivatives;
    fmi2SetRealInputDerivativesTYPE *setRealInputDerivatives;
    fmi2DoStepTYPE *doStep;
    volatile long errors;  /* errors it logged: the engine stops on a new one */
    System *system;
    fmi2CallbackFunctions callbacks;  /* its logger: ours, with this record as its environment */
} Inner;

typedef struct { int vr, inner; char kind; unsigned inner_vr; } Binding;
typedef struct { long slot; int vr, inner; unsigned inner_vr; } Column;

struct System {
    char name[256], resources[PATH_MAX];
    fmi2CallbackFunctions host;
    /* the system's variables, by value reference (resources/variables.txt) */
    int variables;
    char *kinds, *causality;  /* R I B S; p(arameter) i(nput) o(utput) */
    double *reals, *start_reals;  /* start_reals: an Integer's or a Boolean's start too */
    int *integers, *booleans, *set;
    char **strings, **start_strings;
    char **names;
    /* the plan in use */
    Inner inner[MAX_INNER];
    int inner_count, road_inner;
    Binding *bindings;
    int binding_count;
    Column *columns;
    int column_count;
    Call *calls;
    int call_count;
    void *components[MAX_INNER];
    DoStep do_step[MAX_INNER];
    GetReal get_real[MAX_INNER];
    SetReal set_real[MAX_INNER];
    GetDerivatives get_derivatives[MAX_INNER];
    SetDerivatives set_derivatives[MAX_INNER];
    const volatile long *errors[MAX_INNER];
    Schedule schedule;
    long width, road[5];  /* road slots: z, der(z), der(der(z)), v, a */
    double *row, *previous;
    /* the run */
    double start, inner_step, time;
    long step;  /* inner steps done */
    int external, initialized, failed;
    double road_rate, road_second;  /* the external road's derivatives, as the host set them */
};

/* -- messages --------------------------------------------------------------------------------- */

static void say(const System *s, fmi2Status status, const char *format, ...) {
    if (!s->host.logger) return;
    char text[8192];
    va_list arguments;
    va_start(arguments, format);
    vsnprintf(text, sizeof text, format, arguments);
    va_end(arguments);
    const char *category = status >= fmi2Error ? "logStatusError" : "logStatusWarning";
    if (strchr(text, '%')) s->host.logger(s->host.componentEnvironment, s->name, status, category, "%s", text);
    else s->host.logger(s->host.componentEnvironment, s->name, status, category, text);
}

/* The inner FMUs' logger: their messages go to the host's, prefixed by the inner instance. */
static void inner_logger(fmi2ComponentEnvironment environment, fmi2String instance, fmi2Status status,
                         fmi2String category, fmi2String message, ...) {
    Inner *inner = environment;
    char text[8192];
    va_list arguments;
    va_start(arguments, message);
    vsnprintf(text, sizeof text, message ? message : "", arguments);
    va_end(arguments);
    if (status >= fmi2Error && !strstr(text, "Fatal py exception")) inner->errors++;
    System *s = inner->system;
    if (s->host.logger) {
        char full[8400];
        const char *name = instance ? instance : inner->name;
        size_t length = strlen(name);
        if (!strncmp(text, name, length) && text[length] == ':') snprintf(full, sizeof full, "%s", text);
        else snprintf(full, sizeof full, "%s: %s", name, text);  /* which inner FMU says it */
        if (strchr(full, '%')) s->host.logger(s->host.componentEnvironment, s->name, status, category, "%s", full);
        else s->host.logger(s->host.componentEnvironment, s->name, status, category, full);
    }
}

/* -- files ------------------------------------------------------------------------------------ */

static char *read_text(const char *path) {
    FILE *file = fopen(path, "rb");
    if (!file) return NULL;
    fseek(file, 0, SEEK_END);
    long size = ftell(file);
    fseek(file, 0, SEEK_SET);
    char *text = malloc(size + 1);
    if (text && fread(text, 1, size, file) != (size_t)size) { free(text); text = NULL; }
    fclose(file);
    if (text) text[size] = '\0';
    return text;
}

static int locate(System *s) {
    Dl_info info;
    char path[PATH_MAX];
    if (!dladdr((void *)&locate, &info) || !realpath(info.dli_fname, path)) return -1;
    for (int up = 0; up < 3; up++) {  /* <model>.so, linux64, binaries */
        char *slash = strrchr(path, '/');
        if (!slash) return -1;
        *slash = '\0';
    }
    snprintf(s->resources, sizeof s->resources, "%s/resources", path);
    return 0;
}

/* resources/variables.txt: "VR KIND CAUSALITY NAME START" a line. */
static int read_variables(System *s) {
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/variables.txt", s->resources);
    char *text = read_text(path);
    if (!text) return -1;
    int count = 0;
    for (char *c = text; *c; c++) count += *c == '\n';
    s->variables = count;
    s->kinds = calloc(count, 1); s->causality = calloc(count, 1);
    s->reals = calloc(count, sizeof *s->reals); s->booleans = calloc(count, sizeof *s->booleans);
    s->integers = calloc(count, sizeof *s->integers);
    s->set = calloc(count, sizeof *s->set); s->strings = calloc(count, sizeof *s->strings);
    s->names = calloc(count, sizeof *s->names);
    s->start_reals = calloc(count, sizeof *s->start_reals);
    s->start_strings = calloc(count, sizeof *s->start_strings);
    char *save = NULL;
    for (char *line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        int vr; char kind, causality, name[512]; int used = 0;
        if (sscanf(line, "%d %c %c %511s %n", &vr, &kind, &causality, name, &used) < 4 || vr < 0 || vr >= count)
            continue;
        const char *start = line + used;
        s->kinds[vr] = kind; s->causality[vr] = causality; s->names[vr] = strdup(name);
        if (kind == 'R') s->reals[vr] = s->start_reals[vr] = strtod(start, NULL);
        else if (kind == 'I') s->integers[vr] = atoi(start), s->start_reals[vr] = s->integers[vr];
        else if (kind == 'B') s->booleans[vr] = atoi(start), s->start_reals[vr] = s->booleans[vr];
        else s->strings[vr] = strdup(start), s->start_strings[vr] = strdup(start);
    }
    free(text);
    return 0;
}

static int find_variable(const System *s, const char *name) {
    for (int vr = 0; vr < s->variables; vr++)
        if (s->names[vr] && !strcmp(s->names[vr], name)) return vr;
    return -1;
}

/* -- the plan ----------------------------------------------------------------------------------- */

static int inner_index(const System *s, const char *name) {
    for (int i = 0; i < s->inner_count; i++)
        if (!strcmp(s->inner[i].name, name)) return i;
    return -1;
}

#define SYMBOL(member, symbol)                                                                       \
    if (!(inner->member = dlsym(inner->library, symbol))) {                                          \
        say(s, fmi2Error, "%s: its binary has no %s", inner->name, symbol);                          \
        return -1;                                                                                   \
    }

static int load_inner(System *s, Inner *inner) {
    char binary[PATH_MAX * 2];
    snprintf(binary, sizeof binary, "%s/%s/binaries/linux64/%s.so", s->resources, inner->folder, inner->identifier);
    inner->library = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!inner->library) {
        say(s, fmi2Error, "%s: cannot load %s: %s", inner->name, binary, dlerror());
        return -1;
    }
    SYMBOL(instantiate, "fmi2Instantiate") SYMBOL(freeInstance, "fmi2FreeInstance")
    SYMBOL(setupExperiment, "fmi2SetupExperiment") SYMBOL(enterInitializationMode, "fmi2EnterInitializationMode")
    SYMBOL(exitInitializationMode, "fmi2ExitInitializationMode") SYMBOL(terminate, "fmi2Terminate")
    SYMBOL(getReal, "fmi2GetReal") SYMBOL(setReal, "fmi2SetReal") SYMBOL(setInteger, "fmi2SetInteger")
    SYMBOL(setBoolean, "fmi2SetBoolean")
    SYMBOL(setString, "fmi2SetString") SYMBOL(doStep, "fmi2DoStep")
    SYMBOL(getRealOutputDerivatives, "fmi2GetRealOutputDerivatives")
    SYMBOL(setRealInputDerivatives, "fmi2SetRealInputDerivatives")
    inner->callbacks.logger = inner_logger;
    inner->callbacks.allocateMemory = calloc;
    inner->callbacks.freeMemory = free;
    inner->callbacks.componentEnvironment = inner;
    inner->system = s;
    char location[PATH_MAX * 2 + 16];
    snprintf(location, sizeof location, "file://%s/%s/resources", s->resources, inner->folder);
    inner->component = inner->instantiate(inner->name, fmi2CoSimulation, inner->guid, location, &inner->callbacks,
                                          fmi2False, fmi2True);
    if (!inner->component) {
        say(s, fmi2Error, "%s: fmi2Instantiate failed (its messages are above)", inner->name);
        return -1;
    }
    return 0;
}

static long *numbers(char **cursor, long count) {
    long *values = calloc(count ? count : 1, sizeof *values);
    for (long i = 0; i < count; i++) values[i] = strtol(*cursor, cursor, 10);
    return values;
}

/* Read the plan of the configuration and coupling set on the system, load its FMUs and set
   their parameters (the plan's, then the host's). */
static int load_plan(System *s) {
    const char *configuration = s->strings[find_variable(s, "configuration")];
    const char *coupling = s->strings[find_variable(s, "coupling")];
    char path[PATH_MAX * 2];
    snprintf(path, sizeof path, "%s/plans/%s/%s.txt", s->resources, configuration ? configuration : "",
             coupling ? coupling : "");
    char *text = read_text(path);
    if (!text) {
        say(s, fmi2Error, "configuration = '%s', coupling = '%s': no such plan (%s); the configuration must be one "
            "of the SSP's and the coupling one of taylor2, taylor1, gauss-seidel, jacobi", configuration, coupling, path);
        return -1;
    }
    int lines = 1;
    for (char *c = text; *c; c++) lines += *c == '\n';
    s->bindings = calloc(lines, sizeof *s->bindings);
    s->columns = calloc(lines, sizeof *s->columns);
    s->calls = calloc(lines, sizeof *s->calls);
    s->road_inner = -1;
    int status = 0;
    char *save = NULL;
    for (char *line = strtok_r(text, "\n", &save); line && !status; line = strtok_r(NULL, "\n", &save)) {
        char word[16], a[256], b[PATH_MAX], c[256], d[256];
        if (sscanf(line, "%15s", word) != 1) continue;
        if (!strcmp(word, "fmu") && sscanf(line, "fmu %255s %4095s %255s %255s", a, b, c, d) == 4) {
            Inner *inner = &s->inner[s->inner_count];
            snprintf(inner->name, sizeof inner->name, "%s", a);
            snprintf(inner->folder, sizeof inner->folder, "%s", b);
            snprintf(inner->identifier, sizeof inner->identifier, "%s", c);
            snprintf(inner->guid, sizeof inner->guid, "%s", d);
            if (!strcmp(a, "road")) s->road_inner = s->inner_count;
            s->inner_count++;
        } else if (!strcmp(word, "bind")) {
            Binding *binding = &s->bindings[s->binding_count];
            if (sscanf(line, "bind %d %255s %c %u", &binding->vr, a, &binding->kind, &binding->inner_vr) == 4) {
                binding->inner = inner_index(s, a);
                s->binding_count++;
            }
        } else if (!strcmp(word, "width")) {
            s->width = atol(line + 6);
        } else if (!strcmp(word, "column")) {
            Column *column = &s->columns[s->column_count];
            if (sscanf(line, "column %ld %d %255s %u", &column->slot, &column->vr, a, &column->inner_vr) == 4) {
                column->inner = inner_index(s, a);
                s->column_count++;
            }
        } else if (!strcmp(word, "jacobi")) {
            s->schedule.jacobi = atoi(line + 7);
        } else if (!strcmp(word, "call")) {
            char *cursor = line + 5;
            Call *call = &s->calls[s->call_count++];
            call->kind = (int)strtol(cursor, &cursor, 10);
            call->fmu = (int)strtol(cursor, &cursor, 10);
            call->n = (size_t)strtol(cursor, &cursor, 10);
            long *vr = numbers(&cursor, call->n), *order = numbers(&cursor, call->n);
            unsigned *vrs = calloc(call->n ? call->n : 1, sizeof *vrs);
            int *orders = calloc(call->n ? call->n : 1, sizeof *orders);
            for (size_t i = 0; i < call->n; i++) { vrs[i] = (unsigned)vr[i]; orders[i] = (int)order[i]; }
            free(vr); free(order);
            call->vr = vrs; call->order = orders;
            call->slots = numbers(&cursor, call->n);
            call->buffer = calloc(call->n ? call->n : 1, sizeof *call->buffer);
        } else if (!strcmp(word, "road")) {
            char *cursor = line + 5;
            for (int i = 0; i < 5; i++) s->road[i] = strtol(cursor, &cursor, 10);
        }
    }
    free(text);
    return status;
}

/* The plan's parameter lines, then the host's, set on the loaded FMUs (in initialization mode). */
static int set_parameters(System *s) {
    const char *configuration = s->strings[find_variable(s, "configuration")];
    const char *coupling = s->strings[find_variable(s, "coupling")];
    char path[PATH_MAX * 2];
    snprintf(path, sizeof path, "%s/plans/%s/%s.txt", s->resources, configuration, coupling);
    char *text = read_text(path), *save = NULL;
    int status = 0;
    for (char *line = text ? strtok_r(text, "\n", &save) : NULL; line && !status;
         line = strtok_r(NULL, "\n", &save)) {
        char instance[256], kind;
        unsigned vr;
        int used = 0;
        if (strncmp(line, "param ", 6) || sscanf(line, "param %255s %c %u %n", instance, &kind, &vr, &used) < 3)
            continue;
        int i = inner_index(s, instance);
        if (i < 0 || !s->inner[i].component) continue;  /* the road when it is external */
        Inner *inner = &s->inner[i];
        const char *value = line + used;
        if (kind == 'R') { fmi2Real v = strtod(value, NULL); status = inner->setReal(inner->component, &vr, 1, &v) > 1; }
        else if (kind == 'I') { fmi2Integer v = atoi(value); status = inner->setInteger(inner->component, &vr, 1, &v) > 1; }
        else if (kind == 'B') { fmi2Boolean v = atoi(value); status = inner->setBoolean(inner->component, &vr, 1, &v) > 1; }
        else { fmi2String v = value; status = inner->setString(inner->component, &vr, 1, &v) > 1; }
    }
    free(text);
    for (int b = 0; b < s->binding_count && !status; b++) {  /* what the host set: over the plan's values */
        Binding *binding = &s->bindings[b];
        if (!s->set[binding->vr] || binding->inner < 0 || !s->inner[binding->inner].component) continue;
        Inner *inner = &s->inner[binding->inner];
        unsigned vr = binding->inner_vr;
        if (binding->kind == 'R') status = inner->setReal(inner->component, &vr, 1, &s->reals[binding->vr]) > 1;
        else if (binding->kind == 'I') status = inner->setInteger(inner->component, &vr, 1, &s->integers[binding->vr]) > 1;
        else if (binding->kind == 'B') {
            fmi2Boolean v = s->booleans[binding->vr];
            status = inner->setBoolean(inner->component, &vr, 1, &v) > 1;
        } else {
            fmi2String v = s->strings[binding->vr];
            status = inner->setString(inner->component, &vr, 1, &v) > 1;
        }
    }
    for (int vr = 0; vr < s->variables && !status; vr++) {  /* a parameter of an FMU this configuration lacks */
        if (!s->set[vr] || s->causality[vr] != 'p' || !strchr(s->names[vr], '.') || !strcmp(s->names[vr], "road.source"))
            continue;
        int bound = 0;
        for (int b = 0; b < s->binding_count; b++) bound |= s->bindings[b].vr == vr;
        if (!bound) {
            say(s, fmi2Error, "%s was set, but configuration %s has no FMU with that parameter", s->names[vr],
                configuration);
            status = 1;
        }
    }
    return status ? -1 : 0;
}

/* -- running ------------------------------------------------------------------------------------ */

static int failed_call(System *s, const Stop *stop) {
    const char *what = stop->call < 0 ? "fmi2DoStep" : (const char *[]){"fmi2GetReal", "fmi2SetReal",
        "fmi2GetRealOutputDerivatives", "fmi2SetRealInputDerivatives"}[s->calls[stop->call].kind];
    Inner *inner = NULL;
    for (int i = 0, f = 0; i < s->inner_count; i++) {
        if (!s->inner[i].component) continue;
        if (f++ == stop->fmu) inner = &s->inner[i];
    }
    say(s, fmi2Error, "inner component %s: %s %s at t = %g s (step %ld); the system stops here",
        inner ? inner->name : "?", what, stop->status < 0 ? "logged an error" : "failed", s->start +
        (double)stop->step * s->inner_step, stop->step);
    s->failed = 1;
    return -1;
}

/* The external road over the step from the communication point: its value and derivatives s seconds in. */
static void road_at(System *s, double *row, double seconds) {
    if (!s->external) return;
    int z = find_variable(s, "road.input");
    double value = s->reals[z] + seconds * (s->road_rate + 0.5 * seconds * s->road_second);
    double rate = s->road_rate + seconds * s->road_second;
    double values[5] = {value, rate, s->road_second, rate, s->road_second};
    for (int i = 0; i < 5; i++)
        if (s->road[i] > 0) row[s->road[i]] = values[i];
}

/* The schedule for the engine: the loaded FMUs (all but an external road) and their calls. */
static void prepare(System *s) {
    int map[MAX_INNER], f = 0;
    for (int i = 0; i < s->inner_count; i++) {
        map[i] = -1;
        Inner *inner = &s->inner[i];
        if (!inner->component) continue;
        map[i] = f;
        s->components[f] = inner->component;
        s->do_step[f] = (DoStep)inner->doStep;
        s->get_real[f] = (GetReal)inner->getReal;
        s->set_real[f] = (SetReal)inner->setReal;
        s->get_derivatives[f] = (GetDerivatives)inner->getRealOutputDerivatives;
        s->set_derivatives[f] = (SetDerivatives)inner->setRealInputDerivatives;
        s->errors[f] = &inner->errors;
        f++;
    }
    int kept = 0;
    for (int c = 0; c < s->call_count; c++) {
        if (map[s->calls[c].fmu] < 0) continue;  /* the external road's own calls */
        s->calls[kept] = s->calls[c];
        s->calls[kept++].fmu = map[s->calls[c].fmu];
    }
    s->call_count = kept;
    s->schedule.fmus = f;
    s->schedule.components = s->components;
    s->schedule.do_step = s->do_step;
    s->schedule.get_real = s->get_real;
    s->schedule.set_real = s->set_real;
    s->schedule.get_derivatives = s->get_derivatives;
    s->schedule.set_derivatives = s->set_derivatives;
    s->schedule.error_counts = s->errors;
    s->schedule.calls = s->call_count;
    s->schedule.call = s->calls;
    s->schedule.width = s->width;
}

/* The calls of kind `sets` (1: sets, 0: gets, -1: all) once on `row`, as the master initialises. */
static int call_once(System *s, int sets, double *row) {
    for (int c = 0; c < s->call_count; c++) {
        Call *call = &s->calls[c];
        int is_set = call->kind == SET || call->kind == SET_DERIVATIVES;
        if (sets >= 0 && is_set != sets) continue;
        Stop stop = {0, call->fmu, c, 0};
        long before = *s->errors[call->fmu];
        void *component = s->components[call->fmu];
        int status;
        if (is_set) {
            for (size_t i = 0; i < call->n; i++) call->buffer[i] = row[call->slots[i]];
            status = call->kind == SET ? s->set_real[call->fmu](component, call->vr, call->n, call->buffer)
                                       : s->set_derivatives[call->fmu](component, call->vr, call->n, call->order,
                                                                       call->buffer);
        } else {
            status = call->kind == GET ? s->get_real[call->fmu](component, call->vr, call->n, call->buffer)
                                       : s->get_derivatives[call->fmu](component, call->vr, call->n, call->order,
                                                                       call->buffer);
            for (size_t i = 0; i < call->n; i++) row[call->slots[i]] = call->buffer[i];
        }
        if (status > 1 || *s->errors[call->fmu] != before) {
            stop.status = status > 1 ? status : -1;
            return failed_call(s, &stop);
        }
    }
    return 0;
}

static int initialise(System *s) {
    s->row = calloc(s->width, sizeof *s->row);
    s->previous = calloc(s->width, sizeof *s->previous);
    s->row[0] = s->start;
    for (int i = 0; i < s->inner_count; i++) {
        Inner *inner = &s->inner[i];
        if (!inner->component) continue;
        if (inner->setupExperiment(inner->component, fmi2False, 0.0, s->start, fmi2False, 0.0) > 1 ||
            inner->enterInitializationMode(inner->component) > 1) {
            say(s, fmi2Error, "%s: cannot enter initialization mode", inner->name);
            return -1;
        }
    }
    if (set_parameters(s)) return -1;
    for (int c = 0; c < s->column_count; c++) {  /* every FMU checks its parameters (builds its model) */
        Column *column = &s->columns[c];
        Inner *inner = column->inner >= 0 ? &s->inner[column->inner] : NULL;
        double value;
        long before = inner && inner->component ? inner->errors : 0;
        if (inner && inner->component && (inner->getReal(inner->component, &column->inner_vr, 1, &value) > 1 ||
                                          inner->errors != before)) {
            say(s, fmi2Error, "%s rejected its parameters (its message is above)", inner->name);
            return -1;
        }
    }
    prepare(s);
    road_at(s, s->row, 0.0);
    if (s->schedule.jacobi) {
        double *outputs = calloc(s->width, sizeof *outputs);
        for (int round = 0; round < s->schedule.fmus; round++) {
            memcpy(outputs, s->row, s->width * sizeof *outputs);
            if (call_once(s, 1, s->row)) { free(outputs); return -1; }
            if (call_once(s, 0, outputs)) { free(outputs); return -1; }
            memcpy(s->row, outputs, s->width * sizeof *outputs);
            road_at(s, s->row, 0.0);
        }
        free(outputs);
    } else if (call_once(s, -1, s->row)) return -1;
    for (int i = 0; i < s->inner_count; i++)
        if (s->inner[i].component && s->inner[i].exitInitializationMode(s->inner[i].component) > 1) {
            say(s, fmi2Error, "%s: cannot leave initialization mode", s->inner[i].name);
            return -1;
        }
    if (s->schedule.jacobi && call_once(s, 0, s->row)) return -1;
    memcpy(s->previous, s->row, s->width * sizeof *s->row);
    return 0;
}

/* -- FMI 2.0 ------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean logging) {
    (void)guid; (void)location; (void)visible; (void)logging;
    System *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    snprintf(s->name, sizeof s->name, "%s", name ? name : "system");
    if (functions) s->host = *functions;
    if (type != fmi2CoSimulation || locate(s) || read_variables(s)) {
        say(s, fmi2Fatal, "cannot instantiate: %s", type != fmi2CoSimulation ? "co-simulation only"
            : "the FMU's resources (variables.txt) are not where its binary is");
        free(s);
        return NULL;
    }
    return s;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tolerance, fmi2Real start,
                               fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;
    System *s = c;
    s->start = s->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    System *s = c;
    const char *source = s->strings[find_variable(s, "road.source")];
    s->external = source && !strcmp(source, "external");
    s->inner_step = s->reals[find_variable(s, "innerStepSize")];
    if (!(s->inner_step > 0.0 && isfinite(s->inner_step))) {
        say(s, fmi2Error, "innerStepSize = %g s: expected a positive number of seconds", s->inner_step);
        return fmi2Error;
    }
    if (!s->external && !(source && !strcmp(source, "internal"))) {
        say(s, fmi2Error, "road.source = '%s': expected 'internal' or 'external'", source ? source : "");
        return fmi2Error;
    }
    if (load_plan(s)) return fmi2Error;
    for (int i = 0; i < s->inner_count; i++)
        if (!(s->external && i == s->road_inner) && load_inner(s, &s->inner[i])) return fmi2Error;
    if (initialise(s)) return fmi2Error;
    s->initialized = 1;
    return fmi2OK;
}

/* Python's GIL, when the process has a running Python (found among its loaded libraries: the
   host's own, or the one the inner front libraries started). Each inner FMU call takes it for
   itself (pythonfmu's PyGILState_Ensure); in a host that does not hold it (a C tool, or fmpy,
   whose ctypes calls release it) taking it anew for every call costs more than the call, so a
   doStep takes it once for all its inner steps and the inner calls find it held. */
typedef struct {
    int (*initialized)(void);
    int (*ensure)(void);
    void (*release)(int);
} Interpreter;

static const Interpreter *running_python(void) {
    static Interpreter python;
    if (!python.release) {
        python.initialized = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
        python.ensure = (int (*)(void))dlsym(RTLD_DEFAULT, "PyGILState_Ensure");
        python.release = (void (*)(int))dlsym(RTLD_DEFAULT, "PyGILState_Release");
    }
    return python.initialized && python.ensure && python.release && python.initialized() ? &python : NULL;
}

static fmi2Status advance(System *s, long steps);

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real point, fmi2Real size, fmi2Boolean no_prior) {
    (void)no_prior;
    System *s = c;
    if (!s->initialized || s->failed) return fmi2Error;
    double ratio = size / s->inner_step;
    long steps = lround(ratio);
    if (steps < 1 || fabs(ratio - steps) > 1e-9 * ratio) {
        say(s, fmi2Error, "communication step %g s is not a whole number of inner steps of %g s (innerStepSize): "
            "choose a multiple of it", size, s->inner_step);
        return fmi2Error;
    }
    (void)point;  /* the time is the inner steps' counter, t0 + k h, as in the master */
    const Interpreter *python = running_python();
    int gil = python ? python->ensure() : 0;
    fmi2Status status = advance(s, steps);
    if (python) python->release(gil);
    return status;
}

static fmi2Status advance(System *s, long steps) {
    if (s->external && !s->schedule.jacobi) {
        /* the road the host set for this point: the point propagated again with it, as the master
           propagates a point with the road's own values */
        road_at(s, s->row, 0.0);
        if (call_once(s, -1, s->row)) return fmi2Error;
    }
    for (long j = 0; j < steps; j++) {
        Stop stop = {0, 0, 0, 0};
        road_at(s, s->previous, (double)j * s->inner_step);
        road_at(s, s->row, (double)(j + 1) * s->inner_step);
        int outcome = run(&s->schedule, s->row, s->previous, s->row, s->step, 1, LONG_MAX, s->start, s->inner_step,
                          &stop);
        if (outcome == FAILED) return failed_call(s, &stop), fmi2Error;
        if (outcome == NOT_FINITE) {
            say(s, fmi2Error, "a value at t = %g s is not finite; the system stops here", s->row[0]);
            s->failed = 1;
            return fmi2Error;
        }
        s->step++;
        if (!s->schedule.jacobi) memcpy(s->previous, s->row, s->width * sizeof *s->row);
    }
    s->time = s->row[0];
    return fmi2OK;
}

static void free_inners(System *s) {
    for (int i = 0; i < s->inner_count; i++) {
        Inner *inner = &s->inner[i];
        if (!inner->component) continue;
        inner->terminate(inner->component);
        inner->freeInstance(inner->component);
        inner->component = NULL;
    }
}

fmi2Status fmi2Terminate(fmi2Component c) { free_inners(c); return fmi2OK; }

void fmi2FreeInstance(fmi2Component c) {
    System *s = c;
    if (!s) return;
    free_inners(s);
    free(s->row); free(s->previous);
    free(s);
}

fmi2Status fmi2Reset(fmi2Component c) {
    say(c, fmi2Error, "fmi2Reset is not supported: free the instance and instantiate anew");
    return fmi2Error;
}

/* -- values --------------------------------------------------------------------------------------- */

static const Column *column_of(const System *s, fmi2ValueReference vr) {
    for (int c = 0; c < s->column_count; c++)
        if ((fmi2ValueReference)s->columns[c].vr == vr) return &s->columns[c];
    return NULL;
}

static int known(const System *s, fmi2ValueReference vr, char kind) {
    if ((int)vr >= s->variables || s->kinds[vr] != kind) {
        say(s, fmi2Error, "value reference %u: no %s variable of the system FMU", vr,
            kind == 'R' ? "Real" : kind == 'I' ? "Integer" : kind == 'B' ? "Boolean" : "String");
        return 0;
    }
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'R')) return fmi2Error;
        if (s->causality[vr[i]] == 'o') {
            const Column *column = s->initialized ? column_of(s, vr[i]) : NULL;
            value[i] = column ? s->row[column->slot] : (s->initialized ? NAN : 0.0);
        } else value[i] = s->reals[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'R') || s->causality[vr[i]] == 'o') return fmi2Error;
        if (s->causality[vr[i]] == 'p' && s->initialized) {
            say(s, fmi2Error, "%s is a fixed parameter: set it before initialization", s->names[vr[i]]);
            return fmi2Error;
        }
        s->reals[vr[i]] = value[i];
        /* a host may write every parameter's start value: only another value overrides the configuration */
        s->set[vr[i]] = s->causality[vr[i]] != 'p' || value[i] != s->start_reals[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'B')) return fmi2Error;
        value[i] = s->booleans[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'B') || s->initialized) return fmi2Error;
        s->booleans[vr[i]] = value[i] != fmi2False;
        s->set[vr[i]] = s->booleans[vr[i]] != (int)s->start_reals[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'S')) return fmi2Error;
        value[i] = s->strings[vr[i]] ? s->strings[vr[i]] : "";
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'S') || s->initialized) return fmi2Error;
        free(s->strings[vr[i]]);
        s->strings[vr[i]] = strdup(value[i] ? value[i] : "");
        s->set[vr[i]] = !s->start_strings[vr[i]] || strcmp(s->strings[vr[i]], s->start_strings[vr[i]]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'I')) return fmi2Error;
        value[i] = s->integers[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'I')) return fmi2Error;
        if (s->initialized) {
            say(s, fmi2Error, "%s is a fixed parameter: set it before initialization", s->names[vr[i]]);
            return fmi2Error;
        }
        s->integers[vr[i]] = value[i];
        s->set[vr[i]] = value[i] != (int)s->start_reals[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    System *s = c;
    int z = find_variable(s, "road.input");
    for (size_t i = 0; i < n; i++) {
        if ((int)vr[i] != z || order[i] < 1 || order[i] > 2) {
            say(s, fmi2Error, "value reference %u, order %d: the system's only input with derivatives is road.input "
                "(orders 1 and 2)", vr[i], order[i]);
            return fmi2Error;
        }
        if (order[i] == 1) s->road_rate = value[i];
        else s->road_second = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    System *s = c;
    for (size_t i = 0; i < n; i++) {
        const Column *column = s->initialized ? column_of(s, vr[i]) : NULL;
        Inner *inner = column && column->inner >= 0 ? &s->inner[column->inner] : NULL;
        if (inner && !inner->component && s->external) {  /* the external road: its polynomial at the point */
            value[i] = order[i] == 1 ? s->road_rate : order[i] == 2 ? s->road_second : NAN;
            continue;
        }
        if (!inner || inner->getRealOutputDerivatives(inner->component, &column->inner_vr, 1, &order[i], &value[i]) > 1) {
            say(s, fmi2Error, "value reference %u, order %d: no output derivative there", vr[i], order[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* -- what the system FMU does not do -------------------------------------------------------------- */

#define UNSUPPORTED(call) say(c, fmi2Error, "%s is not supported by the system FMU", call); return fmi2Error
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) { (void)state; UNSUPPORTED("fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { (void)state; UNSUPPORTED("fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) { (void)state; UNSUPPORTED("fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state; (void)size; UNSUPPORTED("fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    (void)state; (void)bytes; (void)size; UNSUPPORTED("fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    (void)state; (void)bytes; (void)size; UNSUPPORTED("fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t n_unknown,
                                        const fmi2ValueReference known_[], size_t n_known, const fmi2Real seed[],
                                        fmi2Real sensitivity[]) {
    (void)unknown; (void)n_unknown; (void)known_; (void)n_known; (void)seed; (void)sensitivity;
    UNSUPPORTED("fmi2GetDirectionalDerivative");
}
fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED("fmi2CancelStep"); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status *value) {
    (void)kind; (void)value; UNSUPPORTED("fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    System *s = c;
    if (kind == fmi2LastSuccessfulTime) { *value = s->time; return fmi2OK; }
    UNSUPPORTED("fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Integer *value) {
    (void)kind; (void)value; UNSUPPORTED("fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *value) {
    System *s = c;
    if (kind == fmi2Terminated) { *value = s->failed ? fmi2True : fmi2False; return fmi2OK; }
    UNSUPPORTED("fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind, fmi2String *value) {
    (void)kind; (void)value; UNSUPPORTED("fmi2GetStringStatus");
}
