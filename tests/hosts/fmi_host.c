/*
 * A plain FMI 2.0 co-simulation host, as a C tool (Simulink, Dymola, Silver, fmusim) loads
 * FMUs: it unpacks each .fmu, dlopens binaries/linux64/<model>.so with RTLD_LOCAL, and
 * calls the FMI functions. For the tests only; it knows nothing of Python.
 *
 *     fmi_host PLAN RESULT.csv
 *
 * PLAN, one directive a line ('#' starts a comment):
 *
 *     fmu INSTANCE FILE.fmu|FOLDER     load and instantiate (in this order); a FOLDER is an FMU
 *                                      unpacked already, used where it is
 *     real|int|bool|string INSTANCE VR V a parameter, set in initialization mode
 *     connect FROM VR TO VR            an output feeds an input (plain Jacobi: the outputs
 *                                      of the last communication point, held over the step)
 *     inputs FILE.csv                  input signals, a header line then rows of numbers,
 *                                      one row per communication point (time first)
 *     input INSTANCE VR COLUMN         an input set from a column of that file at each point
 *     derivative INSTANCE VR ORDER COLUMN
 *                                      an input derivative from a column, through
 *                                      fmi2SetRealInputDerivatives (one call per FMU)
 *     output INSTANCE VR               a result column (fmi2GetReal)
 *     output-derivative INSTANCE VR ORDER
 *                                      a result column (fmi2GetRealOutputDerivatives, one
 *                                      call per FMU for every order)
 *     step H                           communication step [s]
 *     stop T                           stop time [s] (start 0)
 *
 * At each point the inputs and derivatives are set, then (Jacobi) every FMU steps, then
 * every output is read; initialization iterates "set every input, get every output" as
 * often as there are FMUs, as libcosim and the project's master (--coupling jacobi) do.
 * With FMI_HOST_TIMING set, it writes the stepping loop's time to the standard error, and keeps the
 * rows in memory until the loop ends (formatting them is not timed; a run that fails writes none).
 * The exit status is 0 when every call succeeded, 1 when an FMI call failed (its message
 * is on the standard error: the host itself never fails on a broken FMU), 2 for a bad plan.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <ftw.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <zlib.h>

#include "fmi2Functions.h"

#define MAX_FMUS 16
#define MAX_ITEMS 512

typedef struct {
    char name[64], folder[4096];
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
    fmi2SetRealInputDerivativesTYPE *setRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *getRealOutputDerivatives;
    fmi2DoStepTYPE *doStep;
} Fmu;

typedef struct { int fmu; fmi2ValueReference vr; int order, column; char kind[8], text[256]; } Item;

static Fmu fmus[MAX_FMUS];
static int fmu_count;
static Item parameters[MAX_ITEMS], connections_from[MAX_ITEMS], connections_to[MAX_ITEMS], inputs[MAX_ITEMS],
    derivatives[MAX_ITEMS], outputs[MAX_ITEMS];
static int parameter_count, connection_count, input_count, derivative_count, output_count;
static double *table;  /* input rows */
static int table_rows, table_columns;

static void logger(fmi2ComponentEnvironment environment, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)environment;
    va_list arguments;
    va_start(arguments, message);
    fprintf(stderr, "[%s] %s (status %d): ", category ? category : "", instance ? instance : "", (int)status);
    vfprintf(stderr, message, arguments);
    fprintf(stderr, "\n");
    va_end(arguments);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

/* -- unzip (stored and deflated entries, as FMUs are packed) ----------------------------------- */

static unsigned little(const unsigned char *p, int bytes) {
    unsigned value = 0;
    for (int i = bytes - 1; i >= 0; i--) value = value << 8 | p[i];
    return value;
}

static int make_parents(char *path) {
    for (char *slash = strchr(path + 1, '/'); slash; slash = strchr(slash + 1, '/')) {
        *slash = '\0';
        mkdir(path, 0755);
        *slash = '/';
    }
    return 0;
}

static int unzip(const char *archive, const char *folder) {
    FILE *file = fopen(archive, "rb");
    if (!file) return -1;
    fseek(file, 0, SEEK_END);
    long size = ftell(file);
    unsigned char *data = malloc(size);
    fseek(file, 0, SEEK_SET);
    if (!data || fread(data, 1, size, file) != (size_t)size) { fclose(file); free(data); return -1; }
    fclose(file);
    long end = size - 22;
    while (end >= 0 && little(data + end, 4) != 0x06054b50) end--;
    if (end < 0) { free(data); return -1; }
    unsigned entries = little(data + end + 10, 2), offset = little(data + end + 16, 4);
    for (unsigned i = 0; i < entries; i++) {
        const unsigned char *central = data + offset;
        unsigned method = little(central + 10, 2), compressed = little(central + 20, 4);
        unsigned original = little(central + 24, 4), name_length = little(central + 28, 2);
        unsigned extra = little(central + 30, 2), comment = little(central + 32, 2);
        unsigned local = little(central + 42, 4);
        char path[8192];
        snprintf(path, sizeof path, "%s/%.*s", folder, (int)name_length, (const char *)central + 46);
        offset += 46 + name_length + extra + comment;
        if (path[strlen(path) - 1] == '/') continue;
        make_parents(path);
        const unsigned char *body = data + local + 30 + little(data + local + 26, 2) + little(data + local + 28, 2);
        unsigned char *content = malloc(original + 1);
        if (method == 0) memcpy(content, body, original);
        else {
            z_stream stream = {0};
            stream.next_in = (unsigned char *)body;
            stream.avail_in = compressed;
            stream.next_out = content;
            stream.avail_out = original;
            if (inflateInit2(&stream, -MAX_WBITS) != Z_OK || inflate(&stream, Z_FINISH) != Z_STREAM_END) {
                free(content); free(data); return -1;
            }
            inflateEnd(&stream);
        }
        FILE *out = fopen(path, "wb");
        if (!out) { free(content); free(data); return -1; }
        fwrite(content, 1, original, out);
        fclose(out);
        if (strstr(path, "/binaries/")) chmod(path, 0755);
        free(content);
    }
    free(data);
    return 0;
}

/* -- the plan ------------------------------------------------------------------------------------ */

static int find(const char *name) {
    for (int i = 0; i < fmu_count; i++)
        if (!strcmp(fmus[i].name, name)) return i;
    fprintf(stderr, "plan: no fmu %s\n", name);
    exit(2);
}

static int read_table(const char *path) {
    FILE *file = fopen(path, "r");
    if (!file) return -1;
    static char line[1 << 16];
    if (!fgets(line, sizeof line, file)) { fclose(file); return -1; }
    table_columns = 1;
    for (char *c = line; *c; c++) table_columns += *c == ',';
    int capacity = 1024;
    table = malloc(sizeof(double) * capacity * table_columns);
    while (fgets(line, sizeof line, file)) {
        if (table_rows == capacity) table = realloc(table, sizeof(double) * (capacity *= 2) * table_columns);
        char *cursor = line;
        for (int j = 0; j < table_columns; j++) {
            table[table_rows * table_columns + j] = strtod(cursor, &cursor);
            if (*cursor == ',') cursor++;
        }
        table_rows++;
    }
    fclose(file);
    return 0;
}

#define CHECK(call, what)                                                                  \
    do {                                                                                   \
        fmi2Status status_ = (call);                                                       \
        if (status_ > fmi2Warning) {                                                       \
            fprintf(stderr, "%s: %s failed with status %d\n", fmus[f].name, what, status_); \
            return 1;                                                                      \
        }                                                                                  \
    } while (0)

static int load(Fmu *fmu, const char *archive, const char *work) {
    struct stat unpacked;
    if (!stat(archive, &unpacked) && S_ISDIR(unpacked.st_mode))
        snprintf(fmu->folder, sizeof fmu->folder, "%s", archive);
    else {
        snprintf(fmu->folder, sizeof fmu->folder, "%s/%s", work, fmu->name);
        mkdir(fmu->folder, 0755);
        if (unzip(archive, fmu->folder)) { fprintf(stderr, "%s: cannot unzip %s\n", fmu->name, archive); return -1; }
    }
    char description[8192], identifier[256] = "", guid[256] = "";
    snprintf(description, sizeof description, "%s/modelDescription.xml", fmu->folder);
    FILE *file = fopen(description, "r");
    static char xml[1 << 20];
    size_t length = file ? fread(xml, 1, sizeof xml - 1, file) : 0;
    if (file) fclose(file);
    xml[length] = '\0';
    const char *at = strstr(xml, "modelIdentifier=\"");
    if (at) sscanf(at + 17, "%255[^\"]", identifier);
    at = strstr(xml, "guid=\"");
    if (at) sscanf(at + 6, "%255[^\"]", guid);
    char binary[8704];
    snprintf(binary, sizeof binary, "%s/binaries/linux64/%s.so", fmu->folder, identifier);
    fmu->library = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!fmu->library) { fprintf(stderr, "%s: dlopen: %s\n", fmu->name, dlerror()); return -1; }
#define SYMBOL(member, symbol) if (!(fmu->member = dlsym(fmu->library, symbol))) { fprintf(stderr, "%s: no %s\n", fmu->name, symbol); return -1; }
    SYMBOL(instantiate, "fmi2Instantiate") SYMBOL(freeInstance, "fmi2FreeInstance")
    SYMBOL(setupExperiment, "fmi2SetupExperiment") SYMBOL(enterInitializationMode, "fmi2EnterInitializationMode")
    SYMBOL(exitInitializationMode, "fmi2ExitInitializationMode") SYMBOL(terminate, "fmi2Terminate")
    SYMBOL(getReal, "fmi2GetReal") SYMBOL(setReal, "fmi2SetReal") SYMBOL(setInteger, "fmi2SetInteger")
    SYMBOL(setBoolean, "fmi2SetBoolean")
    SYMBOL(setString, "fmi2SetString") SYMBOL(doStep, "fmi2DoStep")
    SYMBOL(setRealInputDerivatives, "fmi2SetRealInputDerivatives")
    SYMBOL(getRealOutputDerivatives, "fmi2GetRealOutputDerivatives")
    char location[8704];
    snprintf(location, sizeof location, "file://%s/resources", fmu->folder);
    fmu->component = fmu->instantiate(fmu->name, fmi2CoSimulation, guid, location, &callbacks, fmi2False, fmi2True);
    if (!fmu->component) { fprintf(stderr, "%s: fmi2Instantiate returned NULL\n", fmu->name); return -1; }
    return 0;
}

/* Set the inputs of FMU f: connections from `source` (values by connection), table row. */
static int set_inputs(int f, const double *source, int row) {
    fmi2ValueReference vr[MAX_ITEMS];
    fmi2Real value[MAX_ITEMS];
    fmi2Integer order[MAX_ITEMS];
    size_t n = 0;
    for (int i = 0; i < connection_count; i++)
        if (connections_to[i].fmu == f) { vr[n] = connections_to[i].vr; value[n++] = source[i]; }
    for (int i = 0; i < input_count; i++)
        if (inputs[i].fmu == f) { vr[n] = inputs[i].vr; value[n++] = table[row * table_columns + inputs[i].column]; }
    if (n) CHECK(fmus[f].setReal(fmus[f].component, vr, n, value), "fmi2SetReal");
    n = 0;
    for (int i = 0; i < derivative_count; i++)
        if (derivatives[i].fmu == f) {
            vr[n] = derivatives[i].vr;
            order[n] = derivatives[i].order;
            value[n++] = table[row * table_columns + derivatives[i].column];
        }
    if (n) CHECK(fmus[f].setRealInputDerivatives(fmus[f].component, vr, n, order, value), "fmi2SetRealInputDerivatives");
    return 0;
}

/* Read every connected output into `connected` and every result column into `recorded`. */
/* The outputs of FMU f; their derivatives too once it is initialised (FMI 2.0 allows
   fmi2GetRealOutputDerivatives only after fmi2ExitInitializationMode). */
static int get_outputs(int f, double *connected, double *recorded, int initialised) {
    fmi2ValueReference vr[MAX_ITEMS];
    fmi2Real value[MAX_ITEMS];
    fmi2Integer order[MAX_ITEMS];
    int slot[MAX_ITEMS];
    size_t n = 0;
    for (int i = 0; i < connection_count; i++)
        if (connections_from[i].fmu == f) { vr[n] = connections_from[i].vr; slot[n++] = -1 - i; }
    for (int i = 0; i < output_count; i++)
        if (outputs[i].fmu == f && !outputs[i].order) { vr[n] = outputs[i].vr; slot[n++] = i; }
    if (n) CHECK(fmus[f].getReal(fmus[f].component, vr, n, value), "fmi2GetReal");
    for (size_t k = 0; k < n; k++) {
        if (slot[k] < 0) connected[-1 - slot[k]] = value[k];
        else recorded[slot[k]] = value[k];
    }
    if (!initialised) return 0;
    n = 0;
    for (int i = 0; i < output_count; i++)
        if (outputs[i].fmu == f && outputs[i].order) { vr[n] = outputs[i].vr; order[n] = outputs[i].order; slot[n++] = i; }
    if (n) CHECK(fmus[f].getRealOutputDerivatives(fmus[f].component, vr, n, order, value), "fmi2GetRealOutputDerivatives");
    for (size_t k = 0; k < n; k++) recorded[slot[k]] = value[k];
    return 0;
}

static char work[] = "/tmp/fmi_host_XXXXXX";

static int remove_entry(const char *path, const struct stat *status, int kind, struct FTW *where) {
    (void)status; (void)kind; (void)where;
    return remove(path);
}

static void remove_work(void) { nftw(work, remove_entry, 16, FTW_DEPTH | FTW_PHYS); }

int main(int argc, char **argv) {
    if (argc != 3) { fprintf(stderr, "usage: fmi_host PLAN RESULT.csv\n"); return 2; }
    FILE *plan = fopen(argv[1], "r");
    if (!plan) { fprintf(stderr, "cannot open %s\n", argv[1]); return 2; }
    if (!mkdtemp(work)) return 2;
    atexit(remove_work);  /* the unpacked FMUs go with the host, whichever way it exits */
    double step = 1e-3, stop = 1.0;
    char line[4096], a[256], b[256], c[4096], d[256], e[256];
    while (fgets(line, sizeof line, plan)) {
        int fields = sscanf(line, "%255s %255s %4095s %255s %255s", a, b, c, d, e);
        if (fields < 1 || a[0] == '#') continue;
        if (!strcmp(a, "fmu") && fields == 3) {
            Fmu *fmu = &fmus[fmu_count++];
            snprintf(fmu->name, sizeof fmu->name, "%s", b);
            if (load(fmu, c, work)) return 1;
        } else if ((!strcmp(a, "real") || !strcmp(a, "int") || !strcmp(a, "bool") || !strcmp(a, "string")) && fields >= 4) {
            Item *item = &parameters[parameter_count++];
            item->fmu = find(b); item->vr = (fmi2ValueReference)atol(c);
            snprintf(item->kind, sizeof item->kind, "%s", a); snprintf(item->text, sizeof item->text, "%s", d);
        } else if (!strcmp(a, "connect") && fields == 5) {
            connections_from[connection_count] = (Item){.fmu = find(b), .vr = (fmi2ValueReference)atol(c)};
            connections_to[connection_count++] = (Item){.fmu = find(d), .vr = (fmi2ValueReference)atol(e)};
        } else if (!strcmp(a, "inputs") && fields == 2) {
            if (read_table(b)) { fprintf(stderr, "cannot read %s\n", b); return 2; }
        } else if (!strcmp(a, "input") && fields == 4) {
            inputs[input_count++] = (Item){.fmu = find(b), .vr = (fmi2ValueReference)atol(c), .column = atoi(d)};
        } else if (!strcmp(a, "derivative") && fields == 5) {
            derivatives[derivative_count++] = (Item){.fmu = find(b), .vr = (fmi2ValueReference)atol(c),
                                                     .order = atoi(d), .column = atoi(e)};
        } else if (!strcmp(a, "output") && fields == 3) {
            outputs[output_count++] = (Item){.fmu = find(b), .vr = (fmi2ValueReference)atol(c)};
        } else if (!strcmp(a, "output-derivative") && fields == 4) {
            outputs[output_count++] = (Item){.fmu = find(b), .vr = (fmi2ValueReference)atol(c), .order = atoi(d)};
        } else if (!strcmp(a, "step") && fields == 2) step = atof(b);
        else if (!strcmp(a, "stop") && fields == 2) stop = atof(b);
        else { fprintf(stderr, "plan: cannot read: %s", line); return 2; }
    }
    fclose(plan);
    long steps = lround(stop / step);
    if ((input_count || derivative_count) && table_rows < steps + 1) {
        fprintf(stderr, "plan: the inputs have %d rows, the run needs %ld\n", table_rows, steps + 1);
        return 2;
    }
    double values[MAX_ITEMS] = {0}, previous[MAX_ITEMS] = {0}, recorded[MAX_ITEMS] = {0};
    for (int f = 0; f < fmu_count; f++) {
        CHECK(fmus[f].setupExperiment(fmus[f].component, fmi2False, 0.0, 0.0, fmi2True, stop), "fmi2SetupExperiment");
        CHECK(fmus[f].enterInitializationMode(fmus[f].component), "fmi2EnterInitializationMode");
    }
    for (int i = 0; i < parameter_count; i++) {
        int f = parameters[i].fmu;
        fmi2Component component = fmus[f].component;
        if (!strcmp(parameters[i].kind, "real")) {
            fmi2Real value = atof(parameters[i].text);
            CHECK(fmus[f].setReal(component, &parameters[i].vr, 1, &value), "fmi2SetReal (parameter)");
        } else if (!strcmp(parameters[i].kind, "int")) {
            fmi2Integer value = atoi(parameters[i].text);
            CHECK(fmus[f].setInteger(component, &parameters[i].vr, 1, &value), "fmi2SetInteger");
        } else if (!strcmp(parameters[i].kind, "bool")) {
            fmi2Boolean value = atoi(parameters[i].text);
            CHECK(fmus[f].setBoolean(component, &parameters[i].vr, 1, &value), "fmi2SetBoolean");
        } else {
            fmi2String value = parameters[i].text;
            CHECK(fmus[f].setString(component, &parameters[i].vr, 1, &value), "fmi2SetString");
        }
    }
    for (int iteration = 0; iteration < fmu_count; iteration++) {
        memcpy(previous, values, sizeof values);
        for (int f = 0; f < fmu_count; f++) if (set_inputs(f, previous, 0)) return 1;
        for (int f = 0; f < fmu_count; f++) if (get_outputs(f, values, recorded, 0)) return 1;
    }
    for (int f = 0; f < fmu_count; f++) CHECK(fmus[f].exitInitializationMode(fmus[f].component), "fmi2ExitInitializationMode");
    for (int f = 0; f < fmu_count; f++) if (get_outputs(f, values, recorded, 1)) return 1;
    FILE *result = fopen(argv[2], "w");
    if (!result) return 2;
    fprintf(result, "time");
    for (int i = 0; i < output_count; i++) fprintf(result, ",%s.%u.%d", fmus[outputs[i].fmu].name, outputs[i].vr, outputs[i].order);
    fprintf(result, "\n");
    struct timespec started, ended;
    /* timed: the rows are kept in memory and written after the loop (formatting them is no part of
       the stepping: the project's master keeps its rows as numbers too) */
    double *kept = getenv("FMI_HOST_TIMING") ? malloc((size_t)(steps + 1) * (size_t)(output_count + 1) * sizeof *kept)
                                             : NULL;
    clock_gettime(CLOCK_MONOTONIC, &started);
    for (long k = 0;; k++) {
        if (kept) {
            double *row = kept + (size_t)k * (size_t)(output_count + 1);
            row[0] = k * step;
            memcpy(row + 1, recorded, (size_t)output_count * sizeof *recorded);
        } else {
            fprintf(result, "%.17g", k * step);
            for (int i = 0; i < output_count; i++) fprintf(result, ",%.17g", recorded[i]);
            fprintf(result, "\n");
        }
        if (k == steps) break;
        memcpy(previous, values, sizeof values);
        for (int f = 0; f < fmu_count; f++) if (set_inputs(f, previous, (int)k)) return 1;
        for (int f = 0; f < fmu_count; f++) CHECK(fmus[f].doStep(fmus[f].component, k * step, step, fmi2True), "fmi2DoStep");
        for (int f = 0; f < fmu_count; f++) if (get_outputs(f, values, recorded, 1)) return 1;
    }
    clock_gettime(CLOCK_MONOTONIC, &ended);
    for (long k = 0; kept && k <= steps; k++) {
        const double *row = kept + (size_t)k * (size_t)(output_count + 1);
        fprintf(result, "%.17g", row[0]);
        for (int i = 0; i < output_count; i++) fprintf(result, ",%.17g", row[i + 1]);
        fprintf(result, "\n");
    }
    free(kept);
    fclose(result);
    if (getenv("FMI_HOST_TIMING"))  /* for benchmarks/throughput.py: the stepping loop's own time */
        fprintf(stderr, "stepping: %ld steps in %.9f s\n", steps,
                (double)(ended.tv_sec - started.tv_sec) + 1e-9 * (double)(ended.tv_nsec - started.tv_nsec));
    for (int f = 0; f < fmu_count; f++) {
        fmus[f].terminate(fmus[f].component);
        fmus[f].freeInstance(fmus[f].component);
    }
    return 0;
}
