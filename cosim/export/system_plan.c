/*
 * The system FMU's plan reader (system_plan.h): resources/variables.txt and the plans, read as
 * text and checked record by record, so that the FMI layer (system_fmu.c) only ever runs a plan
 * whose every index is in range.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "runtime.h"
#include "system_plan.h"

#define MAX_VALUES 100000 /* variables of one call, row slots: far above any plan the build writes */

/* The next line of *cursor (cut out in place), or NULL at the end. */
static char *next_line(char **cursor) {
    char *line = *cursor;
    if (!line || !*line) return NULL;
    char *end = strchr(line, '\n');
    if (end) {
        *end = '\0';
        *cursor = end + 1;
    } else *cursor = line + strlen(line);
    return line;
}

static int count_lines(const char *text) {
    int lines = 1;
    for (const char *c = text; *c; c++) lines += *c == '\n';
    return lines;
}

/* An integer in [low, high] at *cursor, which moves past it. */
static int integer(char **cursor, long low, long high, long *value) {
    char *end;
    errno = 0;
    long parsed = strtol(*cursor, &end, 10);
    if (end == *cursor || errno || parsed < low || parsed > high) return -1;
    *cursor = end;
    *value = parsed;
    return 0;
}

/* A word of at most size - 1 characters at *cursor, which moves past it. */
static int word(char **cursor, char *target, size_t size) {
    char *start = *cursor + strspn(*cursor, " \t\r");
    size_t length = strcspn(start, " \t\r");
    if (!length || length >= size) return -1;
    memcpy(target, start, length);
    target[length] = '\0';
    *cursor = start + length;
    return 0;
}

static int nothing_left(const char *cursor) { return cursor[strspn(cursor, " \t\r")] == '\0'; }

static int problem(char *error, size_t size, const char *path, int line, const char *format, ...) {
    int used = snprintf(error, size, "%s, line %d: ", path, line);
    va_list arguments;
    va_start(arguments, format);
    if (used >= 0 && (size_t)used < size) vsnprintf(error + used, size - (size_t)used, format, arguments);
    va_end(arguments);
    return -1;
}

static int type_code(char kind) { return kind && strchr("RIBS", kind) != NULL; }

/* -- variables.txt: "VR KIND CAUSALITY NAME START" a line ---------------------------------------- */

int read_variables(const char *path, Variables *variables, char *error, size_t size) {
    memset(variables, 0, sizeof *variables);
    char *text = read_file(path);
    if (!text) {
        snprintf(error, size, "cannot read %s", path);
        return -1;
    }
    int lines = count_lines(text), status = 0, number = 0;
    variables->kinds = calloc(lines, 1);
    variables->causality = calloc(lines, 1);
    variables->names = calloc(lines, sizeof *variables->names);
    variables->starts = calloc(lines, sizeof *variables->starts);
    if (!variables->kinds || !variables->causality || !variables->names || !variables->starts)
        status = problem(error, size, path, 0, "out of memory");
    char *cursor = text, *line;
    while (!status && (line = next_line(&cursor))) {
        number++;
        if (!line[strspn(line, " \t\r")]) continue;
        long vr;
        char kind[4], causality[4], name[512];
        if (integer(&line, 0, lines - 1, &vr) || word(&line, kind, sizeof kind) ||
            word(&line, causality, sizeof causality) || word(&line, name, sizeof name))
            status = problem(error, size, path, number, "expected VR KIND CAUSALITY NAME START");
        else if (!type_code(kind[0]) || kind[1] || !strchr("pio", causality[0]) || causality[1])
            status = problem(error, size, path, number, "kind '%s' or causality '%s' unknown", kind, causality);
        else if (variables->names[vr])
            status = problem(error, size, path, number, "value reference %ld given twice", vr);
        else {
            variables->kinds[vr] = kind[0];
            variables->causality[vr] = causality[0];
            variables->names[vr] = strdup(name);
            variables->starts[vr] = strdup(*line == ' ' ? line + 1 : line);
            if (vr >= variables->count) variables->count = (int)vr + 1;
        }
    }
    for (int vr = 0; !status && vr < variables->count; vr++)
        if (!variables->names[vr]) status = problem(error, size, path, 0, "no variable of value reference %d", vr);
    free(text);
    if (status) free_variables(variables);
    return status;
}

void free_variables(Variables *variables) {
    for (int vr = 0; variables->names && vr < variables->count; vr++) {
        free(variables->names[vr]);
        free(variables->starts[vr]);
    }
    free(variables->kinds);
    free(variables->causality);
    free(variables->names);
    free(variables->starts);
    memset(variables, 0, sizeof *variables);
}

int find_variable(const Variables *variables, const char *name) {
    for (int vr = 0; vr < variables->count; vr++)
        if (variables->names[vr] && !strcmp(variables->names[vr], name)) return vr;
    return -1;
}

/* -- a plan ----------------------------------------------------------------------------------- */

static int inner_index(const Plan *plan, const char *name) {
    for (int i = 0; i < plan->inner_count; i++)
        if (!strcmp(plan->inner[i].name, name)) return i;
    return -1;
}

/* "call KIND FMU N VR... ORDER... SLOT...": the call's arrays, checked. */
static const char *read_call(Plan *plan, char *cursor, Call *call) {
    long kind, fmu, n;
    if (integer(&cursor, GET, SET_DERIVATIVES, &kind)) return "the kind must be 0 to 3";
    if (integer(&cursor, 0, plan->inner_count - 1, &fmu)) return "the FMU index is not one of the plan's FMUs";
    if (integer(&cursor, 0, MAX_VALUES, &n)) return "the number of variables is out of range";
    call->kind = (int)kind;
    call->fmu = (int)fmu;
    call->n = (size_t)n;
    unsigned *vr = calloc(n ? n : 1, sizeof *vr);
    int *order = calloc(n ? n : 1, sizeof *order);
    long *slots = calloc(n ? n : 1, sizeof *slots);
    call->vr = vr;
    call->order = order;
    call->slots = slots;
    call->buffer = calloc(n ? n : 1, sizeof *call->buffer);
    if (!vr || !order || !slots || !call->buffer) return "out of memory";
    int derivatives = kind == GET_DERIVATIVES || kind == SET_DERIVATIVES;
    long value;
    for (long i = 0; i < n; i++) {
        if (integer(&cursor, 0, 0xFFFFFFFFL, &value)) return "a value reference is not a number";
        vr[i] = (unsigned)value;
    }
    for (long i = 0; i < n; i++) {
        if (integer(&cursor, derivatives ? 1 : 0, derivatives ? 2 : 0, &value))
            return "an order is not 0 (values) or 1 to 2 (derivatives)";
        order[i] = (int)value;
    }
    for (long i = 0; i < n; i++)
        if (integer(&cursor, 1, plan->width - 1, &slots[i])) return "a row slot is outside the row";
    return nothing_left(cursor) ? NULL : "more numbers than the call has variables";
}

/* One record of a plan; NULL, or what is wrong with it. */
static const char *read_record(Plan *plan, const Variables *variables, char *line) {
    char record[16], name[256];
    long a, b;
    if (word(&line, record, sizeof record)) return NULL; /* an empty line */
    if (!strcmp(record, "fmu")) {
        Inner *inner = &plan->inner[plan->inner_count];
        if (word(&line, inner->name, sizeof inner->name) || word(&line, inner->folder, sizeof inner->folder) ||
            word(&line, inner->identifier, sizeof inner->identifier) || word(&line, inner->guid, sizeof inner->guid) ||
            !nothing_left(line))
            return "expected fmu INSTANCE FOLDER MODEL_IDENTIFIER GUID";
        if (inner_index(plan, inner->name) >= 0) return "the instance is named twice";
        if (!strcmp(inner->name, "road")) plan->road_inner = plan->inner_count;
        plan->inner_count++;
    } else if (!strcmp(record, "param")) {
        Setting *setting = &plan->settings[plan->setting_count];
        char kind[4];
        if (word(&line, name, sizeof name) || word(&line, kind, sizeof kind) || !type_code(kind[0]) || kind[1] ||
            integer(&line, 0, 0xFFFFFFFFL, &a))
            return "expected param INSTANCE R|I|B|S VR VALUE";
        if ((setting->inner = inner_index(plan, name)) < 0) return "the instance is none of the plan's FMUs";
        setting->kind = kind[0];
        setting->vr = (unsigned)a;
        setting->value = strdup(*line == ' ' ? line + 1 : line);
        plan->setting_count++;
    } else if (!strcmp(record, "bind")) {
        Binding *binding = &plan->bindings[plan->binding_count];
        char kind[4];
        if (integer(&line, 0, variables->count - 1, &a) || word(&line, name, sizeof name) ||
            word(&line, kind, sizeof kind) || integer(&line, 0, 0xFFFFFFFFL, &b) || !nothing_left(line))
            return "expected bind SYSTEM_VR INSTANCE R|I|B|S VR, the system's value reference among its variables";
        if ((binding->inner = inner_index(plan, name)) < 0) return "the instance is none of the plan's FMUs";
        if (variables->causality[a] != 'p' || variables->kinds[a] != kind[0] || kind[1])
            return "the system variable is not a parameter of that type";
        binding->vr = (int)a;
        binding->kind = kind[0];
        binding->inner_vr = (unsigned)b;
        binding->setting = -1;
        plan->binding_count++;
    } else if (!strcmp(record, "follow")) {
        Follow *follow = &plan->follows[plan->follow_count];
        if (integer(&line, 0, variables->count - 1, &a) || variables->causality[a] != 'p' || variables->kinds[a] != 'R')
            return "expected follow SYSTEM_VR SOURCE_VR..., a Real parameter the sum of others";
        follow->target = (int)a;
        while (!nothing_left(line)) {
            if (follow->count == MAX_FOLLOWED || integer(&line, 0, variables->count - 1, &b) ||
                variables->causality[b] != 'p' || variables->kinds[b] != 'R' || b == a)
                return "expected up to four sources, each another Real parameter";
            follow->sources[follow->count++] = (int)b;
        }
        if (!follow->count) return "expected the sources of the sum";
        plan->follow_count++;
    } else if (!strcmp(record, "width")) {
        if (plan->width || integer(&line, 2, MAX_VALUES, &plan->width) || !nothing_left(line))
            return "expected one width of 2 or more";
    } else if (!strcmp(record, "column") || !strcmp(record, "call") || !strcmp(record, "road")) {
        if (!plan->width) return "comes before the width";
        if (!strcmp(record, "call")) return read_call(plan, line, &plan->calls[plan->call_count++]);
        if (!strcmp(record, "road")) {
            Road *road = &plan->roads[plan->road_count];
            if (integer(&line, 0, variables->count - 1, &a) || variables->causality[a] != 'i')
                return "expected road INPUT_VR and five row slots, the input one of the system's";
            road->input = (int)a;
            for (int i = 0; i < 5; i++)
                if (integer(&line, -1, plan->width - 1, &road->slot[i]) || !road->slot[i])
                    return "expected five row slots after the input (-1: none)";
            for (int r = 0; r < plan->road_count; r++)
                if (plan->roads[r].input == road->input) return "a second road record for one input";
            plan->road_count++;
            return nothing_left(line) ? NULL : "expected five row slots after the input";
        }
        Column *column = &plan->columns[plan->column_count];
        if (integer(&line, 1, plan->width - 1, &column->slot) || integer(&line, 0, variables->count - 1, &a) ||
            word(&line, name, sizeof name) || integer(&line, 0, 0xFFFFFFFFL, &b) || !nothing_left(line))
            return "expected column SLOT SYSTEM_VR INSTANCE VR, the slot in the row";
        if ((column->inner = inner_index(plan, name)) < 0) return "the instance is none of the plan's FMUs";
        if (variables->causality[a] != 'o') return "the system variable is not an output";
        column->vr = (int)a;
        column->inner_vr = (unsigned)b;
        plan->column_count++;
    } else if (!strcmp(record, "jacobi")) {
        if (integer(&line, 0, 1, &a) || !nothing_left(line)) return "expected jacobi 0 or 1";
        plan->jacobi = (int)a;
    } else return "unknown record";
    return NULL;
}

int read_plan(const char *path, const Variables *variables, Plan *plan, char *error, size_t size) {
    memset(plan, 0, sizeof *plan);
    plan->road_inner = -1;
    char *text = read_file(path);
    if (!text) {
        snprintf(error, size, "cannot read %s", path);
        return -1;
    }
    int lines = count_lines(text), number = 0, status = 0;
    plan->inner = calloc(lines, sizeof *plan->inner);
    plan->settings = calloc(lines, sizeof *plan->settings);
    plan->bindings = calloc(lines, sizeof *plan->bindings);
    plan->columns = calloc(lines, sizeof *plan->columns);
    plan->calls = calloc(lines, sizeof *plan->calls);
    plan->roads = calloc(lines, sizeof *plan->roads);
    plan->follows = calloc(lines, sizeof *plan->follows);
    if (!plan->inner || !plan->settings || !plan->bindings || !plan->columns || !plan->calls || !plan->roads ||
        !plan->follows)
        status = problem(error, size, path, 0, "out of memory");
    char *cursor = text, *line;
    while (!status && (line = next_line(&cursor))) {
        number++;
        const char *wrong = read_record(plan, variables, line);
        if (wrong) status = problem(error, size, path, number, "%s", wrong);
    }
    if (!status && (!plan->inner_count || !plan->width))
        status = problem(error, size, path, number, "a plan needs its FMUs and the width of its row");
    for (int b = 0; !status && b < plan->binding_count; b++) /* each binding's value in this configuration */
        for (int p = 0; p < plan->setting_count; p++)
            if (plan->settings[p].inner == plan->bindings[b].inner && plan->settings[p].vr == plan->bindings[b].inner_vr)
                plan->bindings[b].setting = p;
    free(text);
    if (status) free_plan(plan);
    return status;
}

void free_plan(Plan *plan) {
    for (int p = 0; plan->settings && p < plan->setting_count; p++) free(plan->settings[p].value);
    for (int c = 0; plan->calls && c < plan->call_count; c++) {
        free((void *)plan->calls[c].vr);
        free((void *)plan->calls[c].order);
        free((void *)plan->calls[c].slots);
        free(plan->calls[c].buffer);
    }
    free(plan->inner);
    free(plan->settings);
    free(plan->bindings);
    free(plan->columns);
    free(plan->calls);
    free(plan->roads);
    free(plan->follows);
    memset(plan, 0, sizeof *plan);
    plan->road_inner = -1;
}
