/*
 * The logger the master gives every FMU (cosim/runtime/instance.py), compiled into the engine's
 * library with engine.c.
 *
 * FMI 2.0's logger is variadic: a printf format and its arguments, which a ctypes callback cannot
 * take. log_message formats the message and passes the text to the one function set_logger set:
 * the master's router, which lives as long as the process. fmpy's own proxy keeps a single logger
 * for the whole process, that of whichever FMU fmpy instantiated last (fmpy.simulate_fmu's, a
 * user's FMU2Slave), and calls it after that FMU and its logger are gone: an FMU of ours that was
 * kept for the next run and then logged an error crashed the process (measured: a segmentation
 * fault in fmi2GetReal after one fmpy.simulate_fmu in the same process) or lost its message.
 */
#include <stdarg.h>
#include <stdio.h>

#ifndef ENGINE_API
#define ENGINE_API
#endif

typedef void (*PlainLogger)(void *environment, const char *instance, int status, const char *category,
                            const char *message);

static PlainLogger target;

ENGINE_API void set_logger(PlainLogger logger) { target = logger; }

ENGINE_API void log_message(void *environment, const char *instance, int status, const char *category,
                            const char *message, ...) {
    char text[4096];
    va_list arguments;
    va_start(arguments, message);
    vsnprintf(text, sizeof text, message ? message : "", arguments);
    va_end(arguments);
    if (target) target(environment, instance, status, category, text);
}
