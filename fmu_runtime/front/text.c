/*
 * Text helpers of the front library and the system FMUs' binary (front.h): one place for both.
 */
#include <stdio.h>
#include <stdlib.h>

#include "front.h"

void copy_text(char *target, size_t size, const char *source) {
    snprintf(target, size, "%s", source ? source : "");
}

/* The whole file, NUL-terminated (malloc'd), or NULL. */
char *read_file(const char *path) {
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
