/*
 * The binary of ActiveSuspensionSystem.fmu: the whole system as one FMI 2.0 co-simulation FMU,
 * its FMI layer (the plan reader is system_plan.c).
 *
 * It carries the component FMUs, unpacked, under resources/fmus/, and for every configuration
 * and coupling scheme a plan (resources/plans/<configuration>/<coupling>.txt, written by the
 * build from the master's own schedule, cosim/export/system_plan.py). It loads the
 * configuration's FMUs as any C host does (dlopen with RTLD_LOCAL: their front libraries find a
 * Python as they do in a bare C host), sets the plan's parameters and those the host set on it
 * (instance.variable), and initialises them as the master does. A communication step of the host
 * is done as whole inner steps (innerStepSize) by the compiled step engine
 * (cosim/runtime/engine.c): the master's calls, in the master's order, on the master's row. The
 * road is the road FMU (RoadProfile, or the whole car's TwoTrackRoad), or (road.source = external)
 * the system's inputs, one for each of the road's elevations (road.input; road.fl.input, ...),
 * each taken over the communication step as its Taylor polynomial when the host sets its
 * derivatives (fmi2SetRealInputDerivatives), held when it does not.
 *
 * A standalone system FMU carries one Python (resources/python, as a standalone component FMU
 * does): fmi2Instantiate starts it, or joins the one running, through the front library's own
 * interpreter.c, before any inner FMU is loaded; the inner FMUs, which carry none, then run in it.
 *
 * FMI 2.0's state machine (fmu_runtime/front/fmi2_states.h) checks every call. The parameters:
 * every value the host sets overrides the configuration's, whatever it is (its start value too);
 * `configuration` picks the parameter set of the rest; fmi2Get* of a parameter returns the value
 * in effect. In initialization mode the inner FMUs are loaded and initialised when an output is
 * first read (again after a parameter was set), so that outputs read there are the initial
 * values. fmi2Terminate terminates the inner FMUs and keeps them, and the last values, readable;
 * fmi2Reset and fmi2FreeInstance free and unload them.
 *
 * A failure of an inner FMU (a status above fmi2Warning, or an error it logged) makes the call
 * return fmi2Error, with the inner component, its call and the time in the log; an inner FMU that
 * answered fmi2Error or fmi2Fatal is called no more except to be freed. The inner FMUs' own
 * messages reach the host's logger prefixed by their instance names.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "engine.h"
#include "fmi2Functions.h"
#include "fmi2_states.h"
#include "runtime.h"
#include "system_plan.h"

typedef struct {
    char name[256], resources[PATH_MAX];
    fmi2CallbackFunctions host;
    int state;
    Variables variables;
    int configuration, coupling, inner_step_vr, road_source; /* value references of its own */
    /* every variable's value, by value reference: the host's where set[vr], else its start */
    double *reals;
    int *integers, *booleans, *set;
    char **strings;
    /* the plan of `configuration` and `coupling`, and what it was read for */
    Plan plan;
    char *plan_for;
    /* the inner FMUs of the plan, when loaded */
    int loaded;   /* instantiated and initialised with the values the host had set (initialization mode) */
    int dirty;    /* a parameter was set since: load again */
    int stale;    /* an input was set since the row was propagated */
    int exited;   /* the inner FMUs left initialization mode */
    int finished; /* and were terminated (fmi2Terminate) */
    int engine_fmus, *engine_inner; /* the engine's FMUs (all but an external road): the plan's index of each */
    void **components;
    DoStep *do_step;
    GetReal *get_real;
    SetReal *set_real;
    GetDerivatives *get_derivatives;
    SetDerivatives *set_derivatives;
    const volatile long **errors;
    Call *calls;
    Schedule schedule;
    double *row, *previous;
    /* the run */
    double start, inner_step, time;
    long step; /* inner steps done */
    int external;
    double *rates, *seconds; /* each input's first and second derivatives as the host set them, by value reference */
} System;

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

/* -- the system's values ----------------------------------------------------------------------- */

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

/* Every variable at its start value, none set by the host: as newly instantiated. */
static void start_values(System *s) {
    for (int vr = 0; vr < s->variables.count; vr++) {
        const char *start = s->variables.starts[vr];
        char kind = s->variables.kinds[vr];
        s->set[vr] = 0;
        s->reals[vr] = kind == 'R' ? strtod(start, NULL) : 0.0;
        s->integers[vr] = kind == 'I' ? (int)strtol(start, NULL, 10) : 0;
        s->booleans[vr] = kind == 'B' ? (int)strtol(start, NULL, 10) != 0 : 0;
        free(s->strings[vr]);
        s->strings[vr] = kind == 'S' ? strdup(start) : NULL;
    }
}

static int own_variables(System *s, char *error, size_t size) {
    const char *names[] = {"configuration", "coupling", "innerStepSize", "road.source"};
    int *references[] = {&s->configuration, &s->coupling, &s->inner_step_vr, &s->road_source};
    for (size_t i = 0; i < sizeof names / sizeof *names; i++)
        if ((*references[i] = find_variable(&s->variables, names[i])) < 0) {
            snprintf(error, size, "resources/variables.txt has no variable %s", names[i]);
            return -1;
        }
    int count = s->variables.count;
    s->reals = calloc(count, sizeof *s->reals);
    s->integers = calloc(count, sizeof *s->integers);
    s->booleans = calloc(count, sizeof *s->booleans);
    s->set = calloc(count, sizeof *s->set);
    s->strings = calloc(count, sizeof *s->strings);
    s->rates = calloc(count, sizeof *s->rates);
    s->seconds = calloc(count, sizeof *s->seconds);
    if (!s->reals || !s->integers || !s->booleans || !s->set || !s->strings || !s->rates || !s->seconds) {
        snprintf(error, size, "out of memory");
        return -1;
    }
    start_values(s);
    return 0;
}

static void free_values(System *s) {
    for (int vr = 0; s->strings && vr < s->variables.count; vr++) free(s->strings[vr]);
    free(s->reals); free(s->integers); free(s->booleans); free(s->set); free(s->strings);
    free(s->rates); free(s->seconds);
    s->reals = NULL; s->integers = NULL; s->booleans = NULL; s->set = NULL; s->strings = NULL;
    free_variables(&s->variables);
}

/* -- the plan in use ------------------------------------------------------------------------------ */

static void unload(System *s);

/* The plan's name: <configuration>/<coupling>. */
static void plan_key(const System *s, char *key, size_t size) {
    snprintf(key, size, "%s/%s", s->strings[s->configuration], s->strings[s->coupling]);
}

static int plan_matches(const System *s) {
    char key[PATH_MAX];
    plan_key(s, key, sizeof key);
    return s->plan_for && !strcmp(s->plan_for, key);
}

/* The plan of the configuration and coupling set now, read when they changed; -1 (said) if there is none. */
static int current_plan(System *s) {
    const char *configuration = s->strings[s->configuration], *coupling = s->strings[s->coupling];
    char key[PATH_MAX];
    plan_key(s, key, sizeof key);
    if (plan_matches(s)) return 0;
    unload(s);
    free_plan(&s->plan);
    free(s->plan_for);
    s->plan_for = NULL;
    char path[PATH_MAX * 2], error[2048];
    snprintf(path, sizeof path, "%s/plans/%s.txt", s->resources, key);
    if (strchr(configuration, '/') || strchr(coupling, '/') || access(path, R_OK)) {
        say(s, fmi2Error, "configuration = '%s', coupling = '%s': no such plan (%s); the configuration must be one "
            "of the SSP's and the coupling one of taylor2, taylor1, gauss-seidel, jacobi", configuration, coupling, path);
        return -1;
    }
    if (read_plan(path, &s->variables, &s->plan, error, sizeof error)) {
        say(s, fmi2Error, "the plan of configuration %s cannot be read: %s", configuration, error);
        return -1;
    }
    s->plan_for = strdup(key);
    return 0;
}

/* The binding of the system parameter vr in the plan, or NULL. */
static const Binding *binding_of(const System *s, int vr) {
    for (int b = 0; b < s->plan.binding_count; b++)
        if (s->plan.bindings[b].vr == vr) return &s->plan.bindings[b];
    return NULL;
}

/* Whether the plan read is the one in effect: it is read anew in initialization mode, where the
   configuration may change; later it is the plan that runs. */
static int plan_in_effect(System *s) {
    return plan_matches(s) || (s->state == STATE_INITIALIZATION_MODE && !current_plan(s));
}

/* The value in effect of the parameter vr, as text, when it is the configuration's (not set by
   the host; a component parameter of the plan in effect); NULL otherwise. */
static const char *configured(System *s, int vr) {
    if (s->set[vr] || s->variables.causality[vr] != 'p' || !strchr(s->variables.names[vr], '.') ||
        vr == s->road_source)
        return NULL;
    if (!plan_in_effect(s)) return NULL;
    const Binding *binding = binding_of(s, vr);
    return binding && binding->setting >= 0 ? s->plan.settings[binding->setting].value : NULL;
}

/* The value in effect of the Real parameter vr: the host's, else the configuration's. */
static double real_in_effect(System *s, int vr) {
    const char *text = configured(s, vr);
    return text ? strtod(text, NULL) : s->reals[vr];
}

/* The value of a parameter that follows others (the whole car's road wheelbase and tracks: the
   plan's follow records), when it follows them now: the host set one of its sources and not it.
   NAN otherwise (the plan's value, derived by the build from the configuration's, stands). */
static double followed(System *s, int vr) {
    if (s->set[vr] || !plan_in_effect(s)) return NAN;
    for (int f = 0; f < s->plan.follow_count; f++) {
        const Follow *follow = &s->plan.follows[f];
        if (follow->target != vr) continue;
        int moved = 0;
        double sum = 0.0;
        for (int i = 0; i < follow->count; i++) {
            moved |= s->set[follow->sources[i]];
            sum += real_in_effect(s, follow->sources[i]);
        }
        return moved ? sum : NAN;
    }
    return NAN;
}

static const Column *column_of(const System *s, fmi2ValueReference vr) {
    for (int c = 0; c < s->plan.column_count; c++)
        if ((fmi2ValueReference)s->plan.columns[c].vr == vr) return &s->plan.columns[c];
    return NULL;
}

/* -- the inner FMUs -------------------------------------------------------------------------------- */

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
    inner->errors = 0;
    inner->broken = 0;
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

/* `status` of a call of `inner`: fmi2Error or fmi2Fatal leaves it broken; 1 for a failure. */
static int failed(Inner *inner, int status) {
    if (status > fmi2Discard) inner->broken = 1;
    return status > fmi2Warning;
}

/* Free every inner FMU (terminated first when it is stepping) and unload its binary. */
static void unload(System *s) {
    for (int i = 0; i < s->plan.inner_count; i++) {
        Inner *inner = &s->plan.inner[i];
        if (inner->component) {
            if (s->exited && !s->finished && !inner->broken) inner->terminate(inner->component);
            inner->freeInstance(inner->component);
            inner->component = NULL;
        }
        if (inner->library) dlclose(inner->library);
        inner->library = NULL;
    }
    free(s->engine_inner); free(s->components); free(s->do_step); free(s->get_real); free(s->set_real);
    free(s->get_derivatives); free(s->set_derivatives); free(s->errors); free(s->calls);
    free(s->row); free(s->previous);
    s->engine_inner = NULL; s->components = NULL; s->do_step = NULL; s->get_real = NULL; s->set_real = NULL;
    s->get_derivatives = NULL; s->set_derivatives = NULL; s->errors = NULL; s->calls = NULL;
    s->row = NULL; s->previous = NULL;
    s->engine_fmus = 0;
    s->loaded = s->exited = s->finished = s->stale = 0;
}

/* The value `text` of type `kind` set on an inner FMU's variable vr. */
static int set_text(Inner *inner, char kind, unsigned vr, const char *text) {
    if (kind == 'R') { fmi2Real v = strtod(text, NULL); return failed(inner, inner->setReal(inner->component, &vr, 1, &v)); }
    if (kind == 'I') { fmi2Integer v = (fmi2Integer)strtol(text, NULL, 10); return failed(inner, inner->setInteger(inner->component, &vr, 1, &v)); }
    if (kind == 'B') { fmi2Boolean v = strtol(text, NULL, 10) != 0; return failed(inner, inner->setBoolean(inner->component, &vr, 1, &v)); }
    return failed(inner, inner->setString(inner->component, &vr, 1, &text));
}

/* The system value of vr, set on the inner FMU's variable it binds. */
static int set_bound(System *s, const Binding *binding) {
    Inner *inner = &s->plan.inner[binding->inner];
    unsigned vr = binding->inner_vr;
    int value = binding->vr;
    if (binding->kind == 'R') return failed(inner, inner->setReal(inner->component, &vr, 1, &s->reals[value]));
    if (binding->kind == 'I') return failed(inner, inner->setInteger(inner->component, &vr, 1, &s->integers[value]));
    if (binding->kind == 'B') {
        fmi2Boolean v = s->booleans[value];
        return failed(inner, inner->setBoolean(inner->component, &vr, 1, &v));
    }
    fmi2String v = s->strings[value];
    return failed(inner, inner->setString(inner->component, &vr, 1, &v));
}

/* The plan's parameter values, then the host's, on the loaded FMUs (in initialization mode). */
static int set_parameters(System *s) {
    for (int p = 0; p < s->plan.setting_count; p++) {
        const Setting *setting = &s->plan.settings[p];
        Inner *inner = &s->plan.inner[setting->inner];
        if (inner->component && set_text(inner, setting->kind, setting->vr, setting->value)) {
            say(s, fmi2Error, "%s: its parameter %u was refused", inner->name, setting->vr);
            return -1;
        }
    }
    for (int b = 0; b < s->plan.binding_count; b++) {  /* what the host set: over the plan's values */
        const Binding *binding = &s->plan.bindings[b];
        if (s->set[binding->vr] && s->plan.inner[binding->inner].component && set_bound(s, binding)) {
            say(s, fmi2Error, "%s = ... was refused by %s", s->variables.names[binding->vr],
                s->plan.inner[binding->inner].name);
            return -1;
        }
    }
    for (int f = 0; f < s->plan.follow_count; f++) {  /* the road's geometry where the car's moved */
        const Follow *follow = &s->plan.follows[f];
        const Binding *binding = binding_of(s, follow->target);
        double value = followed(s, follow->target);
        Inner *inner = binding ? &s->plan.inner[binding->inner] : NULL;
        if (inner && inner->component && !isnan(value) &&
            failed(inner, inner->setReal(inner->component, &binding->inner_vr, 1, &value))) {
            say(s, fmi2Error, "%s = %g (following the car's) was refused by %s", s->variables.names[follow->target],
                value, inner->name);
            return -1;
        }
    }
    for (int vr = 0; vr < s->variables.count; vr++) {  /* a parameter of an FMU this configuration lacks */
        const char *name = s->variables.names[vr];
        if (s->set[vr] && s->variables.causality[vr] == 'p' && strchr(name, '.') && vr != s->road_source &&
            !binding_of(s, vr)) {
            say(s, fmi2Error, "%s was set, but configuration %s has no FMU with that parameter", name,
                s->strings[s->configuration]);
            return -1;
        }
    }
    return 0;
}

/* -- running ------------------------------------------------------------------------------------ */

static fmi2Status failed_call(System *s, const Stop *stop) {
    const char *what = stop->call < 0 ? "fmi2DoStep" : (const char *[]){"fmi2GetReal", "fmi2SetReal",
        "fmi2GetRealOutputDerivatives", "fmi2SetRealInputDerivatives"}[s->calls[stop->call].kind];
    Inner *inner = stop->fmu >= 0 && stop->fmu < s->engine_fmus ? &s->plan.inner[s->engine_inner[stop->fmu]] : NULL;
    if (inner && stop->status > fmi2Discard) inner->broken = 1;
    say(s, fmi2Error, "inner component %s: %s %s at t = %g s (step %ld); the system stops here",
        inner ? inner->name : "?", what, stop->status < 0 ? "logged an error" : "failed", s->start +
        (double)stop->step * s->inner_step, stop->step);
    return fmi2Error;
}

/* The external road over the step from the communication point: each of its inputs' value and
   derivatives s seconds in. */
static void road_at(System *s, double *row, double seconds) {
    if (!s->external) return;
    for (int r = 0; r < s->plan.road_count; r++) {
        const Road *road = &s->plan.roads[r];
        double first = s->rates[road->input], second = s->seconds[road->input];
        double value = s->reals[road->input] + seconds * (first + 0.5 * seconds * second);
        double rate = first + seconds * second;
        double values[5] = {value, rate, second, rate, second};
        for (int i = 0; i < 5; i++)
            if (road->slot[i] > 0) row[road->slot[i]] = values[i];
    }
}

/* The derivative of order 1 or 2 of the external road's output in row slot `slot`: of the
   polynomial of the input that stands for it (z: the rate and the second derivative; v: the
   second derivative, then 0; a: 0). */
static double road_derivative(const System *s, long slot, int order) {
    for (int r = 0; r < s->plan.road_count; r++) {
        const Road *road = &s->plan.roads[r];
        double first = s->rates[road->input], second = s->seconds[road->input];
        if (slot == road->slot[0]) return order == 1 ? first : second;
        if (slot == road->slot[3]) return order == 1 ? second : 0.0;
    }
    return 0.0;
}

/* The schedule for the engine: the loaded FMUs (all but an external road) and their calls. */
static int prepare(System *s) {
    int count = s->plan.inner_count, *map = calloc(count, sizeof *map);
    s->engine_inner = calloc(count, sizeof *s->engine_inner);
    s->components = calloc(count, sizeof *s->components);
    s->do_step = calloc(count, sizeof *s->do_step);
    s->get_real = calloc(count, sizeof *s->get_real);
    s->set_real = calloc(count, sizeof *s->set_real);
    s->get_derivatives = calloc(count, sizeof *s->get_derivatives);
    s->set_derivatives = calloc(count, sizeof *s->set_derivatives);
    s->errors = calloc(count, sizeof *s->errors);
    s->calls = calloc(s->plan.call_count + 1, sizeof *s->calls);
    s->row = calloc(s->plan.width, sizeof *s->row);
    s->previous = calloc(s->plan.width, sizeof *s->previous);
    if (!map || !s->engine_inner || !s->components || !s->do_step || !s->get_real || !s->set_real ||
        !s->get_derivatives || !s->set_derivatives || !s->errors || !s->calls || !s->row || !s->previous) {
        free(map);
        say(s, fmi2Error, "out of memory");
        return -1;
    }
    int f = 0;
    for (int i = 0; i < count; i++) {
        map[i] = -1;
        Inner *inner = &s->plan.inner[i];
        if (!inner->component) continue;
        map[i] = f;
        s->engine_inner[f] = i;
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
    for (int c = 0; c < s->plan.call_count; c++) {  /* the plan stays as read: the external road's calls left out */
        if (map[s->plan.calls[c].fmu] < 0) continue;
        s->calls[kept] = s->plan.calls[c];
        s->calls[kept++].fmu = map[s->plan.calls[c].fmu];
    }
    free(map);
    s->engine_fmus = f;
    s->schedule = (Schedule){f, s->components, s->do_step, s->get_real, s->set_real, s->get_derivatives,
                             s->set_derivatives, s->errors, kept, s->calls, s->plan.jacobi, s->plan.width};
    return 0;
}

/* The calls of kind `sets` (1: sets, 0: gets, -1: all; `values`: but the derivative functions)
   once on `row`, as the master initialises. */
static int call_calls(System *s, int sets, int values, double *row) {
    for (int c = 0; c < s->schedule.calls; c++) {
        Call *call = &s->calls[c];
        int is_set = call->kind == SET || call->kind == SET_DERIVATIVES;
        if ((sets >= 0 && is_set != sets) || (values && call->kind != GET && call->kind != SET)) continue;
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
        if (status > fmi2Warning || *s->errors[call->fmu] != before) {
            stop.status = status > fmi2Warning ? status : -1;
            failed_call(s, &stop);
            return -1;
        }
    }
    return 0;
}

static int call_once(System *s, int sets, double *row) { return call_calls(s, sets, 0, row); }

/* The row of the start: the inputs the host set (the external road) propagated through the FMUs,
   as the master initialises (Jacobi: as often as there are FMUs). In initialization mode, where
   FMI 2.0 allows no output derivatives, the values only: fmi2ExitInitializationMode propagates
   the point again with its derivatives. */
static int propagate(System *s) {
    road_at(s, s->row, 0.0);
    if (!s->schedule.jacobi) return call_calls(s, -1, 1, s->row);
    double *outputs = calloc(s->plan.width, sizeof *outputs);
    int status = outputs ? 0 : -1;
    for (int round = 0; round < s->schedule.fmus && !status; round++) {
        memcpy(outputs, s->row, s->plan.width * sizeof *outputs);
        status = call_once(s, 1, s->row) || call_once(s, 0, outputs);
        memcpy(s->row, outputs, s->plan.width * sizeof *outputs);
        road_at(s, s->row, 0.0);
    }
    free(outputs);
    return status;
}

/* The plan's FMUs loaded, in initialization mode with their parameters, and the row of the start. */
static int load(System *s) {
    unload(s);
    s->external = !strcmp(s->strings[s->road_source], "external");
    if (!s->external && strcmp(s->strings[s->road_source], "internal")) {
        say(s, fmi2Error, "road.source = '%s': expected 'internal' or 'external'", s->strings[s->road_source]);
        return -1;
    }
    for (int i = 0; i < s->plan.inner_count; i++)
        if (!(s->external && i == s->plan.road_inner) && load_inner(s, &s->plan.inner[i])) return -1;
    for (int i = 0; i < s->plan.inner_count; i++) {
        Inner *inner = &s->plan.inner[i];
        if (inner->component && (failed(inner, inner->setupExperiment(inner->component, fmi2False, 0.0, s->start,
                                                                      fmi2False, 0.0)) ||
                                 failed(inner, inner->enterInitializationMode(inner->component)))) {
            say(s, fmi2Error, "%s: cannot enter initialization mode", inner->name);
            return -1;
        }
    }
    if (set_parameters(s)) return -1;
    for (int c = 0; c < s->plan.column_count; c++) {  /* every FMU checks its parameters (builds its model) */
        const Column *column = &s->plan.columns[c];
        Inner *inner = &s->plan.inner[column->inner];
        double value;
        long before = inner->errors;
        unsigned vr = column->inner_vr;
        if (inner->component && (failed(inner, inner->getReal(inner->component, &vr, 1, &value)) ||
                                 inner->errors != before)) {
            say(s, fmi2Error, "%s rejected its parameters (its message is above)", inner->name);
            return -1;
        }
    }
    if (prepare(s)) return -1;
    s->row[0] = s->start;
    s->loaded = 1;
    s->dirty = 0;
    s->stale = 0;
    return propagate(s);
}

/* In initialization mode: the FMUs loaded with every value set so far, the row propagated. */
static int initial_values(System *s) {
    if (current_plan(s)) return -1;
    if (!s->loaded || s->dirty) return load(s);
    if (s->stale) {
        s->stale = 0;
        return propagate(s);
    }
    return 0;
}

/* -- the state machine ------------------------------------------------------------------------- */

static System *allowed(fmi2Component c, const char *function, int mask) {
    System *s = c;
    if (!s || (s->state & mask)) return s;
    char text[1024];
    illegal_call_text(text, sizeof text, function, s->state, mask);
    say(s, fmi2Error, "%s", text);
    s->state = state_after(s->state, fmi2Error);
    return NULL;
}

#define BEGIN(function) \
    System *s = allowed(c, #function, MASK_##function); \
    if (!s) return fmi2Error;

static fmi2Status settle(System *s, fmi2Status status, int next) {
    s->state = status <= fmi2Warning ? next : state_after(s->state, status);
    return status;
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
    s->plan.road_inner = -1;
    char path[PATH_MAX + 32], error[2048] = "";
    if (type != fmi2CoSimulation) snprintf(error, sizeof error, "co-simulation only");
    else if (locate(s)) snprintf(error, sizeof error, "cannot find the FMU's folder from its binary");
    else {
        snprintf(path, sizeof path, "%s/variables.txt", s->resources);
        if (!read_variables(path, &s->variables, error, sizeof error)) own_variables(s, error, sizeof error);
    }
    snprintf(path, sizeof path, "%s/python/runtime.txt", s->resources);
    if (!error[0] && !access(path, R_OK) && ensure_python(s->resources, error, sizeof error) == fmi2OK)
        error[0] = '\0';  /* a standalone system FMU: its Python started (or joined) for the inner FMUs */
    if (error[0]) {
        say(s, fmi2Fatal, "cannot instantiate: %s", error);
        free_values(s);
        free(s);
        return NULL;
    }
    s->state = STATE_INSTANTIATED;
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    System *s = c;
    if (!s) return;
    unload(s);
    free_plan(&s->plan);
    free(s->plan_for);
    free_values(s);
    free(s);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    (void)on; (void)n; (void)categories;
    BEGIN(fmi2SetDebugLogging)
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tolerance, fmi2Real start,
                               fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;
    BEGIN(fmi2SetupExperiment)
    if (!isfinite(start)) {
        say(s, fmi2Error, "fmi2SetupExperiment: start time %g s is not a finite number", start);
        return settle(s, fmi2Error, s->state);
    }
    s->start = s->time = start;
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    BEGIN(fmi2EnterInitializationMode)
    return settle(s, fmi2OK, STATE_INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    BEGIN(fmi2ExitInitializationMode)
    s->inner_step = s->reals[s->inner_step_vr];
    if (!(s->inner_step > 0.0 && isfinite(s->inner_step))) {
        say(s, fmi2Error, "innerStepSize = %g s: expected a positive number of seconds", s->inner_step);
        return settle(s, fmi2Error, s->state);
    }
    if (initial_values(s)) return settle(s, fmi2Error, s->state);
    for (int i = 0; i < s->plan.inner_count; i++) {
        Inner *inner = &s->plan.inner[i];
        if (inner->component && failed(inner, inner->exitInitializationMode(inner->component))) {
            say(s, fmi2Error, "%s: cannot leave initialization mode", inner->name);
            return settle(s, fmi2Error, s->state);
        }
    }
    s->exited = 1;
    s->step = 0;
    if (call_once(s, s->schedule.jacobi ? 0 : -1, s->row)) return settle(s, fmi2Error, s->state);
    memcpy(s->previous, s->row, s->plan.width * sizeof *s->row);
    return settle(s, fmi2OK, STATE_STEP_COMPLETE);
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
        if (outcome == FAILED) return failed_call(s, &stop);
        if (outcome == NOT_FINITE) {
            say(s, fmi2Error, "a value at t = %g s is not finite; the system stops here", s->row[0]);
            return fmi2Error;
        }
        s->step++;
        if (!s->schedule.jacobi) memcpy(s->previous, s->row, s->plan.width * sizeof *s->row);
    }
    s->time = s->row[0];
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real point, fmi2Real size, fmi2Boolean no_prior) {
    (void)no_prior;
    BEGIN(fmi2DoStep)
    double ratio = size / s->inner_step;
    long steps = isfinite(ratio) && ratio < 1e12 ? lround(ratio) : 0;
    if (steps < 1 || fabs(ratio - steps) > 1e-9 * ratio) {
        say(s, fmi2Error, "communication step %g s is not a whole number of inner steps of %g s (innerStepSize): "
            "choose a multiple of it", size, s->inner_step);
        return settle(s, fmi2Error, s->state);
    }
    if (!(fabs(point - s->time) <= 0.5 * s->inner_step)) {  /* the time is the inner steps' counter, t0 + k h */
        say(s, fmi2Error, "fmi2DoStep from t = %g s: the system is at t = %g s (the end of its last step)", point,
            s->time);
        return settle(s, fmi2Error, s->state);
    }
    const Interpreter *python = running_python();
    int gil = python ? python->ensure() : 0;
    fmi2Status status = advance(s, steps);
    if (python) python->release(gil);
    return settle(s, status, STATE_STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    BEGIN(fmi2Terminate)
    for (int i = 0; i < s->plan.inner_count; i++) {
        Inner *inner = &s->plan.inner[i];
        if (inner->component && !inner->broken) failed(inner, inner->terminate(inner->component));
    }
    s->finished = 1;
    return settle(s, fmi2OK, STATE_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c) {
    BEGIN(fmi2Reset)
    unload(s);
    free_plan(&s->plan);
    free(s->plan_for);
    s->plan_for = NULL;
    start_values(s);
    s->start = s->time = s->inner_step = 0.0;
    s->step = 0;
    s->external = s->dirty = 0;
    memset(s->rates, 0, s->variables.count * sizeof *s->rates);
    memset(s->seconds, 0, s->variables.count * sizeof *s->seconds);
    return settle(s, fmi2OK, STATE_INSTANTIATED);
}

/* -- values --------------------------------------------------------------------------------------- */

static int known(const System *s, fmi2ValueReference vr, char kind) {
    if (vr >= (fmi2ValueReference)s->variables.count || s->variables.kinds[vr] != kind) {
        say(s, fmi2Error, "value reference %u: no %s variable of the system FMU", vr,
            kind == 'R' ? "Real" : kind == 'I' ? "Integer" : kind == 'B' ? "Boolean" : "String");
        return 0;
    }
    return 1;
}

/* vr may be set now: an input always (in the states fmi2Set* is allowed in), a parameter before the
   inner FMUs left initialization mode. */
static int settable(System *s, fmi2ValueReference vr) {
    if (s->variables.causality[vr] == 'o') {
        say(s, fmi2Error, "%s is an output: it cannot be set", s->variables.names[vr]);
        return 0;
    }
    if (s->variables.causality[vr] == 'p' && s->state == STATE_STEP_COMPLETE) {
        say(s, fmi2Error, "%s is a fixed parameter: set it before initialization ends", s->variables.names[vr]);
        return 0;
    }
    if (s->variables.causality[vr] == 'p') s->dirty = 1;
    else s->stale = 1;
    s->set[vr] = 1;
    return 1;
}

#define ARRAYS(function)                                                                   \
    if (n && (!vr || !value)) {                                                             \
        say(s, fmi2Error, "%s: %zu values asked with a NULL array", #function, n);         \
        return settle(s, fmi2Error, s->state);                                            \
    }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    BEGIN(fmi2GetReal)
    ARRAYS(fmi2GetReal)
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'R')) return settle(s, fmi2Error, s->state);
        if (s->variables.causality[vr[i]] == 'o') {
            if (s->state == STATE_INITIALIZATION_MODE && initial_values(s)) return settle(s, fmi2Error, s->state);
            const Column *column = s->row ? column_of(s, vr[i]) : NULL;
            value[i] = column ? s->row[column->slot] : NAN;
        } else {
            double follows = followed(s, (int)vr[i]);
            value[i] = isnan(follows) ? real_in_effect(s, (int)vr[i]) : follows;
        }
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    BEGIN(fmi2SetReal)
    ARRAYS(fmi2SetReal)
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'R') || !settable(s, vr[i])) return settle(s, fmi2Error, s->state);
        s->reals[vr[i]] = value[i];
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    BEGIN(fmi2GetInteger)
    ARRAYS(fmi2GetInteger)
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'I')) return settle(s, fmi2Error, s->state);
        const char *text = configured(s, vr[i]);
        value[i] = text ? (fmi2Integer)strtol(text, NULL, 10) : s->integers[vr[i]];
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    BEGIN(fmi2SetInteger)
    ARRAYS(fmi2SetInteger)
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'I') || !settable(s, vr[i])) return settle(s, fmi2Error, s->state);
        s->integers[vr[i]] = value[i];
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    BEGIN(fmi2GetBoolean)
    ARRAYS(fmi2GetBoolean)
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'B')) return settle(s, fmi2Error, s->state);
        const char *text = configured(s, vr[i]);
        value[i] = text ? strtol(text, NULL, 10) != 0 : s->booleans[vr[i]];
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    BEGIN(fmi2SetBoolean)
    ARRAYS(fmi2SetBoolean)
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'B') || !settable(s, vr[i])) return settle(s, fmi2Error, s->state);
        s->booleans[vr[i]] = value[i] != fmi2False;
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    BEGIN(fmi2GetString)
    ARRAYS(fmi2GetString)
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'S')) return settle(s, fmi2Error, s->state);
        const char *text = configured(s, vr[i]);
        value[i] = text ? text : s->strings[vr[i]] ? s->strings[vr[i]] : "";
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    BEGIN(fmi2SetString)
    ARRAYS(fmi2SetString)
    for (size_t i = 0; i < n; i++) {
        if (!known(s, vr[i], 'S') || !settable(s, vr[i])) return settle(s, fmi2Error, s->state);
        char *copy = strdup(value[i] ? value[i] : "");
        if (!copy) return settle(s, fmi2Error, s->state);
        free(s->strings[vr[i]]);
        s->strings[vr[i]] = copy;
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    BEGIN(fmi2SetRealInputDerivatives)
    if (n && (!vr || !order || !value)) {
        say(s, fmi2Error, "fmi2SetRealInputDerivatives: %zu values asked with a NULL array", n);
        return settle(s, fmi2Error, s->state);
    }
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= (fmi2ValueReference)s->variables.count || s->variables.causality[vr[i]] != 'i' || order[i] < 1 ||
            order[i] > 2) {
            char inputs[2048] = "";
            for (int v = 0; v < s->variables.count; v++)
                if (s->variables.causality[v] == 'i' && strlen(inputs) + strlen(s->variables.names[v]) + 8 < sizeof inputs)
                    strcat(strcat(inputs, *inputs ? ", " : ""), s->variables.names[v]);
            say(s, fmi2Error, "value reference %u, order %d: the system's inputs with derivatives are %s (orders 1 and "
                "2)", vr[i], order[i], inputs);
            return settle(s, fmi2Error, s->state);
        }
        if (order[i] == 1) s->rates[vr[i]] = value[i];
        else s->seconds[vr[i]] = value[i];
        s->stale = 1;
    }
    return settle(s, fmi2OK, s->state);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    BEGIN(fmi2GetRealOutputDerivatives)
    if (n && (!vr || !order || !value)) {
        say(s, fmi2Error, "fmi2GetRealOutputDerivatives: %zu values asked with a NULL array", n);
        return settle(s, fmi2Error, s->state);
    }
    for (size_t i = 0; i < n; i++) {
        const Column *column = s->loaded ? column_of(s, vr[i]) : NULL;
        Inner *inner = column ? &s->plan.inner[column->inner] : NULL;
        if (inner && !inner->component && s->external && (order[i] == 1 || order[i] == 2)) {
            value[i] = road_derivative(s, column->slot, order[i]);  /* the external road: its polynomial */
            continue;
        }
        if (inner && inner->broken) {
            say(s, fmi2Error, "value reference %u: inner component %s has failed, and is called no more", vr[i],
                inner->name);
            return settle(s, fmi2Error, s->state);
        }
        unsigned inner_vr = column ? column->inner_vr : 0;
        if (!inner || !inner->component ||
            failed(inner, inner->getRealOutputDerivatives(inner->component, &inner_vr, 1, &order[i], &value[i]))) {
            say(s, fmi2Error, "value reference %u, order %d: no output derivative there", vr[i], order[i]);
            return settle(s, fmi2Error, s->state);
        }
    }
    return settle(s, fmi2OK, s->state);
}

/* -- status ----------------------------------------------------------------------------------------- */

#define UNSUPPORTED(function) \
    say(s, fmi2Error, "%s is not supported by the system FMU", #function); \
    return settle(s, fmi2Error, s->state);

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    BEGIN(fmi2GetRealStatus)
    if (kind == fmi2LastSuccessfulTime && value) {
        *value = s->time;
        return settle(s, fmi2OK, s->state);
    }
    UNSUPPORTED(fmi2GetRealStatus)
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean *value) {
    BEGIN(fmi2GetBooleanStatus)
    if (kind == fmi2Terminated && value) {
        *value = fmi2False;  /* the system never asks to end a run */
        return settle(s, fmi2OK, s->state);
    }
    UNSUPPORTED(fmi2GetBooleanStatus)
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status *value) {
    (void)kind; (void)value;
    BEGIN(fmi2GetStatus)
    UNSUPPORTED(fmi2GetStatus)
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Integer *value) {
    (void)kind; (void)value;
    BEGIN(fmi2GetIntegerStatus)
    UNSUPPORTED(fmi2GetIntegerStatus)
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind, fmi2String *value) {
    (void)kind; (void)value;
    BEGIN(fmi2GetStringStatus)
    UNSUPPORTED(fmi2GetStringStatus)
}
fmi2Status fmi2CancelStep(fmi2Component c) {
    BEGIN(fmi2CancelStep)
    UNSUPPORTED(fmi2CancelStep)
}

/* -- what the system FMU does not do (canGetAndSetFMUstate="false") --------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    BEGIN(fmi2GetFMUstate)
    UNSUPPORTED(fmi2GetFMUstate)
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    (void)state;
    BEGIN(fmi2SetFMUstate)
    UNSUPPORTED(fmi2SetFMUstate)
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    BEGIN(fmi2FreeFMUstate)
    UNSUPPORTED(fmi2FreeFMUstate)
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state; (void)size;
    BEGIN(fmi2SerializedFMUstateSize)
    UNSUPPORTED(fmi2SerializedFMUstateSize)
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    (void)state; (void)bytes; (void)size;
    BEGIN(fmi2SerializeFMUstate)
    UNSUPPORTED(fmi2SerializeFMUstate)
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    (void)state; (void)bytes; (void)size;
    BEGIN(fmi2DeSerializeFMUstate)
    UNSUPPORTED(fmi2DeSerializeFMUstate)
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t n_unknown,
                                        const fmi2ValueReference known_[], size_t n_known, const fmi2Real seed[],
                                        fmi2Real sensitivity[]) {
    (void)unknown; (void)n_unknown; (void)known_; (void)n_known; (void)seed; (void)sensitivity;
    BEGIN(fmi2GetDirectionalDerivative)
    UNSUPPORTED(fmi2GetDirectionalDerivative)
}
