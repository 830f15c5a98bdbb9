/* The compiled step engine's schedule and stop records (engine.c), shared by the master's
   binding (cosim/runtime/engine.py mirrors them with ctypes) and the system FMU's front. */
#ifndef SUSPENSION_ENGINE_H
#define SUSPENSION_ENGINE_H

#include <stddef.h>

typedef int (*DoStep)(void *, double, double, int);
typedef int (*GetReal)(void *, const unsigned *, size_t, double *);
typedef int (*SetReal)(void *, const unsigned *, size_t, const double *);
typedef int (*GetDerivatives)(void *, const unsigned *, size_t, const int *, double *);
typedef int (*SetDerivatives)(void *, const unsigned *, size_t, const int *, const double *);

enum { GET = 0, SET = 1, GET_DERIVATIVES = 2, SET_DERIVATIVES = 3 };
enum { RAN = 0, FAILED = 1, NOT_FINITE = 2 };

typedef struct {
    int kind, fmu;
    size_t n;
    const unsigned *vr;
    const int *order;    /* derivative calls: the order of each variable */
    const long *slots;   /* row indices: get: where values go; set: where they come from */
    double *buffer;      /* n values */
} Call;

typedef struct {
    int fmus;
    void **components;
    DoStep *do_step;
    GetReal *get_real;
    SetReal *set_real;
    GetDerivatives *get_derivatives;
    SetDerivatives *set_derivatives;
    const volatile long *const *error_counts;  /* per FMU: the count of errors it logged so far */
    int calls;
    const Call *call;
    int jacobi;
    long width;  /* row length: time, then the columns */
} Schedule;

typedef struct {
    long step;    /* the step from t_step (or the point t_step+1) that failed */
    int fmu, call;  /* the FMU, and the call's index in the schedule (-1: fmi2DoStep) */
    int status;     /* the FMI status, or -1 when an error was logged with fmi2OK */
} Stop;


/* The master's library exports run (ENGINE_API, set by cosim/runtime/engine.py); the system FMU,
   which compiles the engine in, keeps it hidden with the rest of its symbols. */
#ifndef ENGINE_API
#define ENGINE_API
#endif

ENGINE_API int run(const Schedule *s, double *row, double *previous, double *data, long k0, long count, long stride,
                   double t0, double h, Stop *stop);

#endif
