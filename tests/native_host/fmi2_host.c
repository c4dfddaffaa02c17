/*
 * fmi2_host.c - a minimal FMI 2.0 co-simulation host in plain C (no Python in it).
 *
 * It loads an unzipped FMU's binaries/linux64/<modelIdentifier>.so with dlopen(), resolves the
 * FMI 2.0 functions with dlsym(), runs a fixed-step co-simulation with constant inputs and prints
 * a CSV of time and the requested real outputs to stdout. Every non-OK status is reported on
 * stderr; FMU log messages go to stderr through the logger callback.
 *
 * Build:  gcc -std=c11 -O2 -Wall -Wextra -o fmi2_host fmi2_host.c -ldl
 * Usage:  fmi2_host -d UNZIPPED_DIR -m MODEL_IDENTIFIER -g GUID -h STEP -n STEPS -o VR,VR,...
 *                   [-r VR=REAL]... [-i VR=INT]... [-s VR=TEXT]... [-u VR=REAL]... [-t T0] [-q]
 *   -r/-i/-s  start value of a real / integer / string variable (set before initialisation)
 *   -u        value of a real input, set before initialisation and again before every step
 *   -q        instantiate with loggingOn = false (pythonfmu 0.7 then suppresses all messages)
 *   -x        leave through exit() and the libraries' destructors instead of _exit() (see below)
 *
 * Exit codes: 0 all OK; 1 finished, but some call returned fmi2Warning; 2 usage error;
 * 3 the shared library or a function could not be loaded; 4 fmi2Instantiate returned NULL;
 * 5 an FMI call returned fmi2Discard, fmi2Error, fmi2Fatal or fmi2Pending (run stopped).
 *
 * Teardown (pythonfmu 0.7 FMUs; hexsim's own runtime runs nothing at exit): pythonfmu
 * finalises its embedded CPython (Py_Finalize) in a destructor of the FMU library,
 * i.e. inside exit(). With numpy/scipy loaded, glibc then aborts the process in
 * numpy's bundled libgfortran destructor ("free(): corrupted unsorted chunks", SIGABRT) after
 * all FMI work is done. So by default this host frees the instance, flushes its output and
 * ends with _exit(), which runs no library destructors; -x shows the abort.
 *
 * The FMI 2.0 types below are the few this host needs, written after the standard's
 * fmi2TypesPlatform.h / fmi2FunctionTypes.h (a stable, small C ABI).
 */
#define _XOPEN_SOURCE 700 /* realpath, getopt */
#include <dlfcn.h>
#include <limits.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---- FMI 2.0 platform types (fmi2TypesPlatform.h) ---------------------------------------- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
#define fmi2True 1
#define fmi2False 0

/* ---- FMI 2.0 function types (fmi2FunctionTypes.h) ---------------------------------------- */
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component fmi2InstantiateTYPE(fmi2String, fmi2Type, fmi2String, fmi2String,
                                          const fmi2CallbackFunctions *, fmi2Boolean,
                                          fmi2Boolean);
typedef void fmi2FreeInstanceTYPE(fmi2Component);
typedef fmi2Status fmi2SetupExperimentTYPE(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                           fmi2Boolean, fmi2Real);
typedef fmi2Status fmi2EnterInitializationModeTYPE(fmi2Component);
typedef fmi2Status fmi2ExitInitializationModeTYPE(fmi2Component);
typedef fmi2Status fmi2TerminateTYPE(fmi2Component);
typedef fmi2Status fmi2GetRealTYPE(fmi2Component, const fmi2ValueReference[], size_t,
                                   fmi2Real[]);
typedef fmi2Status fmi2SetRealTYPE(fmi2Component, const fmi2ValueReference[], size_t,
                                   const fmi2Real[]);
typedef fmi2Status fmi2SetIntegerTYPE(fmi2Component, const fmi2ValueReference[], size_t,
                                      const fmi2Integer[]);
typedef fmi2Status fmi2SetStringTYPE(fmi2Component, const fmi2ValueReference[], size_t,
                                     const fmi2String[]);
typedef fmi2Status fmi2DoStepTYPE(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);

/* ---- host ------------------------------------------------------------------------------- */
enum { EXIT_WARNING = 1, EXIT_USAGE = 2, EXIT_LOAD = 3, EXIT_INSTANTIATE = 4, EXIT_STATUS = 5 };
#define MAX_VARS 256

static const char *status_name(fmi2Status s) {
    static const char *names[] = {"fmi2OK",    "fmi2Warning", "fmi2Discard",
                                  "fmi2Error", "fmi2Fatal",   "fmi2Pending"};
    return (s >= fmi2OK && s <= fmi2Pending) ? names[s] : "unknown status";
}

/* pythonfmu 0.7 passes its already formatted text as the format argument and no further
 * arguments, so the message is printed verbatim (a '%' in a Python traceback must not be read
 * as a conversion). */
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] %s %s: %s\n", status_name(status), instance ? instance : "?",
            category ? category : "-", message ? message : "");
    fflush(stderr);
}

typedef struct {
    fmi2ValueReference vr;
    const char *text; /* raw value text after '=' */
} Assignment;

typedef struct {
    Assignment items[MAX_VARS];
    size_t n;
} AssignmentList;

static int parse_vr(const char *s, char **end, fmi2ValueReference *vr) {
    unsigned long v = strtoul(s, end, 10);
    if (*end == s || v > UINT_MAX) return -1;
    *vr = (fmi2ValueReference)v;
    return 0;
}

static int add_assignment(AssignmentList *list, const char *arg) {
    char *end;
    if (list->n >= MAX_VARS) return -1;
    if (parse_vr(arg, &end, &list->items[list->n].vr) != 0 || *end != '=') return -1;
    list->items[list->n].text = end + 1;
    list->n++;
    return 0;
}

static int parse_real(const char *s, double *out) {
    char *end;
    *out = strtod(s, &end); /* accepts "nan", "inf" and "-3.5e2" */
    return (end == s || *end != '\0') ? -1 : 0;
}

static int parse_int(const char *s, int *out) {
    char *end;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || v < INT_MIN || v > INT_MAX) return -1;
    *out = (int)v;
    return 0;
}

static void usage(const char *prog) {
    fprintf(stderr,
            "usage: %s -d DIR -m MODEL_IDENTIFIER -g GUID -h STEP -n STEPS -o VR[,VR...]\n"
            "          [-r VR=REAL]... [-i VR=INT]... [-s VR=TEXT]... [-u VR=REAL]... [-t T0] "
            "[-q] [-x]\n",
            prog);
}

/* The worst status seen so far decides the exit code. */
static fmi2Status worst = fmi2OK;

/* Returns 0 if the run may go on (OK or Warning), -1 if it must stop. */
static int check(fmi2Status s, const char *call, double t) {
    if (s == fmi2OK) return 0;
    fprintf(stderr, "fmi2_host: %s returned %s at t=%.17g\n", call, status_name(s), t);
    if (s > worst) worst = s;
    return s == fmi2Warning ? 0 : -1;
}

#define RESOLVE(name)                                                                      \
    name##TYPE *name = (name##TYPE *)dlsym(lib, #name);                                     \
    if (!name) {                                                                            \
        fprintf(stderr, "fmi2_host: symbol %s not found: %s\n", #name, dlerror());          \
        return EXIT_LOAD;                                                                   \
    }

int main(int argc, char **argv) {
    const char *dir = NULL, *model_id = NULL, *guid = NULL, *outs = NULL;
    double h = 0.0, t = 0.0;
    long steps = -1;
    int logging_on = fmi2True, normal_exit = 0;
    AssignmentList reals = {0}, ints = {0}, strs = {0}, inputs = {0};
    int opt;
    while ((opt = getopt(argc, argv, "d:m:g:h:n:o:r:i:s:u:t:qx")) != -1) {
        int bad = 0;
        switch (opt) {
        case 'd': dir = optarg; break;
        case 'm': model_id = optarg; break;
        case 'g': guid = optarg; break;
        case 'o': outs = optarg; break;
        case 'h': bad = parse_real(optarg, &h) != 0 || !(h > 0.0); break;
        case 't': bad = parse_real(optarg, &t) != 0; break;
        case 'n': {
            char *end;
            steps = strtol(optarg, &end, 10);
            bad = end == optarg || *end != '\0' || steps < 0;
            break;
        }
        case 'r': bad = add_assignment(&reals, optarg) != 0; break;
        case 'i': bad = add_assignment(&ints, optarg) != 0; break;
        case 's': bad = add_assignment(&strs, optarg) != 0; break;
        case 'u': bad = add_assignment(&inputs, optarg) != 0; break;
        case 'q': logging_on = fmi2False; break;
        case 'x': normal_exit = 1; break;
        default: bad = 1;
        }
        if (bad) {
            fprintf(stderr, "fmi2_host: bad option -%c %s\n", opt, optarg ? optarg : "");
            usage(argv[0]);
            return EXIT_USAGE;
        }
    }
    if (!dir || !model_id || !guid || !outs || h <= 0.0 || steps < 0) {
        usage(argv[0]);
        return EXIT_USAGE;
    }

    /* value references and values, parsed before anything is loaded */
    fmi2ValueReference out_vr[MAX_VARS];
    size_t n_out = 0;
    for (const char *p = outs; *p;) {
        char *end;
        if (n_out >= MAX_VARS || parse_vr(p, &end, &out_vr[n_out]) != 0 ||
            (*end != ',' && *end != '\0')) {
            fprintf(stderr, "fmi2_host: bad output list '%s'\n", outs);
            return EXIT_USAGE;
        }
        n_out++;
        p = *end == ',' ? end + 1 : end;
    }
    fmi2ValueReference real_vr[MAX_VARS], int_vr[MAX_VARS], str_vr[MAX_VARS], in_vr[MAX_VARS];
    fmi2Real real_val[MAX_VARS], in_val[MAX_VARS];
    fmi2Integer int_val[MAX_VARS];
    fmi2String str_val[MAX_VARS];
    for (size_t k = 0; k < reals.n; k++) {
        real_vr[k] = reals.items[k].vr;
        if (parse_real(reals.items[k].text, &real_val[k]) != 0) {
            fprintf(stderr, "fmi2_host: bad real '%s'\n", reals.items[k].text);
            return EXIT_USAGE;
        }
    }
    for (size_t k = 0; k < ints.n; k++) {
        int_vr[k] = ints.items[k].vr;
        if (parse_int(ints.items[k].text, &int_val[k]) != 0) {
            fprintf(stderr, "fmi2_host: bad integer '%s'\n", ints.items[k].text);
            return EXIT_USAGE;
        }
    }
    for (size_t k = 0; k < strs.n; k++) {
        str_vr[k] = strs.items[k].vr;
        str_val[k] = strs.items[k].text;
    }
    for (size_t k = 0; k < inputs.n; k++) {
        in_vr[k] = inputs.items[k].vr;
        if (parse_real(inputs.items[k].text, &in_val[k]) != 0) {
            fprintf(stderr, "fmi2_host: bad input '%s'\n", inputs.items[k].text);
            return EXIT_USAGE;
        }
    }

    /* absolute paths: the shared library and the resources URI */
    char absdir[PATH_MAX];
    if (!realpath(dir, absdir)) {
        perror("fmi2_host: FMU folder");
        return EXIT_USAGE;
    }
    char so_path[PATH_MAX + 512], resources[PATH_MAX + 64];
    snprintf(so_path, sizeof so_path, "%s/binaries/linux64/%s.so", absdir, model_id);
    snprintf(resources, sizeof resources, "file://%s/resources", absdir); /* file:///abs/... */

    void *lib = dlopen(so_path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "fmi2_host: dlopen failed: %s\n", dlerror());
        return EXIT_LOAD;
    }
    RESOLVE(fmi2Instantiate)
    RESOLVE(fmi2SetupExperiment)
    RESOLVE(fmi2EnterInitializationMode)
    RESOLVE(fmi2ExitInitializationMode)
    RESOLVE(fmi2SetReal)
    RESOLVE(fmi2SetInteger)
    RESOLVE(fmi2SetString)
    RESOLVE(fmi2DoStep)
    RESOLVE(fmi2GetReal)
    RESOLVE(fmi2Terminate)
    RESOLVE(fmi2FreeInstance)

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("native", fmi2CoSimulation, guid, resources, &callbacks,
                                      fmi2False, logging_on);
    if (!c) {
        fprintf(stderr, "fmi2_host: fmi2Instantiate returned NULL\n");
        return EXIT_INSTANTIATE;
    }

    fmi2Real values[MAX_VARS];
    int failed = 0;
    fmi2Status s = fmi2OK;
#define CALL(expr, name)                                                                   \
    do {                                                                                    \
        s = (expr);                                                                         \
        if (check(s, name, t) != 0) {                                                       \
            failed = 1;                                                                     \
            goto done;                                                                      \
        }                                                                                   \
    } while (0)

    CALL(fmi2SetupExperiment(c, fmi2False, 0.0, t, fmi2False, 0.0), "fmi2SetupExperiment");
    if (reals.n) CALL(fmi2SetReal(c, real_vr, reals.n, real_val), "fmi2SetReal");
    if (ints.n) CALL(fmi2SetInteger(c, int_vr, ints.n, int_val), "fmi2SetInteger");
    if (strs.n) CALL(fmi2SetString(c, str_vr, strs.n, str_val), "fmi2SetString");
    if (inputs.n) CALL(fmi2SetReal(c, in_vr, inputs.n, in_val), "fmi2SetReal(inputs)");
    CALL(fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode");
    CALL(fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode");

    printf("time");
    for (size_t k = 0; k < n_out; k++) printf(",%u", out_vr[k]);
    printf("\n");
    const double t0 = t;
    for (long i = 0;; i++) {
        CALL(fmi2GetReal(c, out_vr, n_out, values), "fmi2GetReal");
        printf("%.17g", t);
        for (size_t k = 0; k < n_out; k++) printf(",%.17g", values[k]);
        printf("\n");
        fflush(stdout);
        if (i == steps) break;
        if (inputs.n) CALL(fmi2SetReal(c, in_vr, inputs.n, in_val), "fmi2SetReal(inputs)");
        CALL(fmi2DoStep(c, t, h, fmi2True), "fmi2DoStep");
        t = t0 + (double)(i + 1) * h; /* no accumulated round-off, as fmpy */
    }
    s = fmi2OK;

done:
    /* FMI 2.0 state machine: after fmi2Fatal nothing may be called; after fmi2Error only
     * fmi2FreeInstance (or reset); after OK, Warning or Discard fmi2Terminate first. */
    if (s != fmi2Fatal) {
        if (s != fmi2Error && s != fmi2Pending) {
            fmi2Status st = fmi2Terminate(c);
            if (check(st, "fmi2Terminate", t) != 0) failed = 1;
        }
        fmi2FreeInstance(c);
    }
    /* the library is not dlclose()d: pythonfmu keeps CPython alive until the library unloads */
    int code = failed ? EXIT_STATUS : (worst == fmi2Warning ? EXIT_WARNING : 0);
    fflush(stdout);
    fflush(stderr);
    if (!normal_exit) _exit(code); /* skip library destructors: see "Teardown" above */
    return code;
}
