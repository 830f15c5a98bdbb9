/*
 * What the front library shares with the system FMUs' binary (cosim/export/system_fmu.c): the text
 * helpers (text.c) and a Python in the process (interpreter.c), which a standalone system FMU
 * starts from the runtime it carries before its inner FMUs join it.
 */
#ifndef SUSPENSION_RUNTIME_H
#define SUSPENSION_RUNTIME_H

#include <stddef.h>

#include "fmi2Functions.h"

/* text.c */
void copy_text(char *target, size_t size, const char *source);
char *read_file(const char *path); /* the whole file, NUL-terminated (malloc'd), or NULL */

/* interpreter.c: a Python in the process for the FMU whose resources folder is `resources`: 0, or
   the status (fmi2Error, fmi2Fatal) with the reason in error. */
fmi2Status ensure_python(const char *resources, char *error, size_t size);
/* interpreter.c: 1 if that Python is the host's own, 0 if an FMU started it (no host code to
   give a KeyboardInterrupt or SystemExit back to: they are the model's failure). */
int python_is_the_hosts(void);

#endif
