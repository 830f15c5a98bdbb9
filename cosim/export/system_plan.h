/*
 * What the system FMU reads from its resources (system_plan.c): its variables
 * (resources/variables.txt) and the plan of a configuration and coupling
 * (resources/plans/<configuration>/<coupling>.txt, written by cosim/export/system_plan.py, whose
 * description gives the records). Every count and index is checked: a file the reader cannot take
 * is refused with the line and what is wrong with it.
 */
#ifndef SUSPENSION_SYSTEM_PLAN_H
#define SUSPENSION_SYSTEM_PLAN_H

#include <limits.h>
#include <stddef.h>

#include "engine.h"
#include "fmi2Functions.h"

/* The system's variables, by value reference. */
typedef struct {
    int count;
    char *kinds;     /* R I B S */
    char *causality; /* p(arameter) i(nput) o(utput) */
    char **names;
    char **starts;   /* each start value as written */
} Variables;

/* One inner FMU of a plan, and (when loaded) its binary and instance. */
typedef struct Inner {
    char name[64], folder[PATH_MAX], identifier[128], guid[128];
    void *library;
    fmi2Component component;
    int broken; /* it answered fmi2Error or fmi2Fatal: called no more, but to be freed */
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
    volatile long errors; /* errors it logged: the engine stops on a new one */
    void *system;
    fmi2CallbackFunctions callbacks; /* its logger: the system's, with this record as its environment */
} Inner;

typedef struct { int inner; char kind; unsigned vr; char *value; } Setting;   /* param: a configuration's value */
typedef struct { int vr, inner, setting; char kind; unsigned inner_vr; } Binding; /* bind; setting: its param or -1 */
typedef struct { long slot; int vr, inner; unsigned inner_vr; } Column;       /* column */
/* road: a system input that stands for the road's output at a wheel when the road is external; its
   row slots z, der(z), der(der(z)), v, a (-1: none) */
typedef struct { int input; long slot[5]; } Road;
/* follow: a Real parameter that is the sum of others in effect unless the host sets it */
#define MAX_FOLLOWED 4
typedef struct { int target, sources[MAX_FOLLOWED], count; } Follow;

typedef struct {
    Inner *inner;
    int inner_count, road_inner;
    Setting *settings;
    int setting_count;
    Binding *bindings;
    int binding_count;
    Column *columns;
    int column_count;
    Call *calls;
    int call_count;
    Road *roads;
    int road_count;
    Follow *follows;
    int follow_count;
    long width;
    int jacobi;
} Plan;

/* 0, or -1 with the reason in error (the file and line). */
int read_variables(const char *path, Variables *variables, char *error, size_t size);
int read_plan(const char *path, const Variables *variables, Plan *plan, char *error, size_t size);
void free_variables(Variables *variables);
void free_plan(Plan *plan); /* the records only: its inner FMUs must be freed first */
int find_variable(const Variables *variables, const char *name);

#endif
