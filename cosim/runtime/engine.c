/*
 * The master's step loop in C: a prepared schedule run over FMU instances through their FMI
 * function pointers (cosim/runtime/engine.py prepares it; cosim/runtime/master.py keeps
 * everything else: loading, parameters, initialisation, results, errors, progress).
 *
 * A schedule is the list of FMI calls of one communication point, in the order the master
 * propagated them (cosim.runtime.schedule): gets of outputs into the row, sets of inputs from it,
 * and the two derivative functions, each on value references prepared once, with the row slots
 * they read or fill. run() steps the system from communication point k0 for `count` steps:
 *
 *   propagated (every scheme but Jacobi): every FMU steps from t_k, then the calls run in order
 *   on the row of t_k+1;
 *   Jacobi: the sets take the previous point's row, every FMU steps, the gets fill the new row.
 *
 * Time is t0 + k h from the integer counter, as in the master. Every stride-th row is recorded
 * into the caller's table. The loop stops at the first call that returns a status above
 * fmi2Warning, or during which the FMU logged an error (the host's logger counts those in
 * error_counts, one per FMU), or at the first communication point with a non-finite value,
 * and says where in the Stop record: the step, the FMU, the call and its status.
 */
#include <math.h>

#include "engine.h"

static int invoke(const Schedule *s, const Call *c, double *row) {
    void *component = s->components[c->fmu];
    size_t i;
    switch (c->kind) {
    case GET: {
        int status = s->get_real[c->fmu](component, c->vr, c->n, c->buffer);
        for (i = 0; i < c->n; i++) row[c->slots[i]] = c->buffer[i];
        return status;
    }
    case SET:
        for (i = 0; i < c->n; i++) c->buffer[i] = row[c->slots[i]];
        return s->set_real[c->fmu](component, c->vr, c->n, c->buffer);
    case GET_DERIVATIVES: {
        int status = s->get_derivatives[c->fmu](component, c->vr, c->n, c->order, c->buffer);
        for (i = 0; i < c->n; i++) row[c->slots[i]] = c->buffer[i];
        return status;
    }
    default:
        for (i = 0; i < c->n; i++) c->buffer[i] = row[c->slots[i]];
        return s->set_derivatives[c->fmu](component, c->vr, c->n, c->order, c->buffer);
    }
}

/* 0, or the failure of FMU f's last call (status, or -1 for an error logged with fmi2OK). */
static int failed(const Schedule *s, int f, int status, long before, int *reported) {
    if (status > 1) { *reported = status; return 1; }
    if (*s->error_counts[f] != before) { *reported = -1; return 1; }
    return 0;
}

static int call_all(const Schedule *s, int from_kind, double *row, long k, Stop *stop) {
    for (int i = 0; i < s->calls; i++) {
        const Call *c = &s->call[i];
        if (from_kind >= 0 && (c->kind == SET || c->kind == SET_DERIVATIVES) != from_kind) continue;
        long before = *s->error_counts[c->fmu];
        int status = invoke(s, c, row);
        if (failed(s, c->fmu, status, before, &stop->status)) {
            stop->step = k; stop->fmu = c->fmu; stop->call = i;
            return 1;
        }
    }
    return 0;
}

static int step_all(const Schedule *s, double time, double h, long k, Stop *stop) {
    for (int f = 0; f < s->fmus; f++) {
        long before = *s->error_counts[f];
        int status = s->do_step[f](s->components[f], time, h, 1);
        if (failed(s, f, status, before, &stop->status)) {
            stop->step = k; stop->fmu = f; stop->call = -1;
            return 1;
        }
    }
    return 0;
}

static int all_finite(const double *row, long width) {
    for (long i = 0; i < width; i++)
        if (!isfinite(row[i])) return 0;
    return 1;
}

/* Steps k0 .. k0 + count - 1. `row` is the point being propagated (propagated) or the one being
   read (Jacobi), `previous` the last point (Jacobi only); `data` the table of every stride-th
   row (rows of `width`, its time column already filled). RAN, FAILED or NOT_FINITE (then `row`
   holds the point that had a non-finite value). */
ENGINE_API int run(const Schedule *s, double *row, double *previous, double *data, long k0, long count, long stride,
                   double t0, double h, Stop *stop) {
    for (long k = k0; k < k0 + count; k++) {
        if (s->jacobi && call_all(s, 1, previous, k, stop)) return FAILED;
        if (step_all(s, t0 + (double)k * h, h, k, stop)) return FAILED;
        row[0] = t0 + (double)(k + 1) * h;
        if (call_all(s, s->jacobi ? 0 : -1, row, k, stop)) return FAILED;
        if (!all_finite(row, s->width)) { stop->step = k; return NOT_FINITE; }
        if ((k + 1) % stride == 0) {
            double *target = data + ((k + 1) / stride) * s->width;
            for (long i = 1; i < s->width; i++) target[i] = row[i];
        }
        if (s->jacobi)  /* the point just read is the next step's previous one */
            for (long i = 0; i < s->width; i++) previous[i] = row[i];
    }
    return RAN;
}
