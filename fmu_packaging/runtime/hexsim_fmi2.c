/* hexsim's FMI 2.0 co-simulation runtime: the C API of an FMU over a Python HexsimSlave.
 *
 * One library, copied into each FMU as binaries/<platform>/<modelIdentifier>.{so,dll}. It
 * needs no Python headers and links no libpython: the few CPython C-API functions it uses are
 * looked up at run time, in the process if a Python is already loaded (a Python host such as
 * FMPy), else in the libpython it loads itself (RTLD_GLOBAL) and initialises (a native host such
 * as ecos or a C program: no LD_PRELOAD needed). See fmu_packaging/runtime/README.md.
 *
 * Hot path: Real values live in the slave's value store (a Python array('d') indexed by value
 * reference, locked against resizing); fmi2GetReal/fmi2SetReal copy between it and the caller's
 * array in C, with no Python call and no GIL. Integer/Boolean/String go to Python in one call per
 * fmi2 call, the vr and value arrays passed as memoryviews over the caller's memory. Every call
 * into Python holds the GIL through PyGILState_Ensure/Release, from whatever thread it comes;
 * fmi2DoStep calls slave.do_step(t, h) by one vectorcall of an interned name. A Python host may
 * take the three per-step calls as Python C functions (hexsim_fmi2_host_calls, at the end): no
 * ctypes in between. Any failure gives fmi2Error and a message through the logger callback;
 * fmi2Discard is not used. Nothing runs at library unload or process exit (no static
 * destructors, no Py_Finalize): the interpreter simply ends with the process.
 */

#ifndef _WIN32
#define _GNU_SOURCE 1 /* dl_iterate_phdr, RTLD_DEFAULT */
#endif
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define HX_EXPORT __declspec(dllexport)
#else
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <link.h>
#include <sys/file.h>
#include <unistd.h>
#if defined(__x86_64__) && defined(__GLIBC__)
/* bind the glibc 2.2.5 versions (libdl), so the library loads on glibc < 2.34 too */
__asm__(".symver dlopen,dlopen@GLIBC_2.2.5");
__asm__(".symver dlsym,dlsym@GLIBC_2.2.5");
__asm__(".symver dlclose,dlclose@GLIBC_2.2.5");
__asm__(".symver dladdr,dladdr@GLIBC_2.2.5");
__asm__(".symver memcpy,memcpy@GLIBC_2.2.5");
#endif
#define HX_EXPORT __attribute__((visibility("default")))
#endif

/* ---- FMI 2.0 types (fmi2TypesPlatform.h / fmi2FunctionTypes.h) --------------------------- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus,
    fmi2PendingStatus,
    fmi2LastSuccessfulTime,
    fmi2Terminated
} fmi2StatusKind;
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

/* ---- the CPython C API, resolved at run time ------------------------------------------- */
typedef struct _object PyObject;
typedef ptrdiff_t Py_ssize_t;
typedef int PyGILState_STATE;
typedef struct {
    const char *ml_name;
    PyObject *(*ml_meth)(PyObject *, PyObject *);
    int ml_flags;
    const char *ml_doc;
} PyMethodDef;
#define HX_METH_VARARGS 0x0001
#define HX_METH_NOARGS 0x0004
#define HX_METH_FASTCALL 0x0080
#define HX_PyBUF_READ 0x100
#define HX_PyBUF_WRITE 0x200
#define HX_Py_file_input 257
#define HX_PY_VECTORCALL_ARGUMENTS_OFFSET ((size_t)1 << (8 * sizeof(size_t) - 1))

#define PY_API(X)                                                                          \
    X(int, Py_IsInitialized, (void))                                                       \
    X(void, Py_InitializeEx, (int))                                                        \
    X(void *, PyEval_SaveThread, (void))                                                   \
    X(PyGILState_STATE, PyGILState_Ensure, (void))                                         \
    X(void, PyGILState_Release, (PyGILState_STATE))                                        \
    X(PyObject *, PyImport_ImportModule, (const char *))                                   \
    X(PyObject *, PyImport_ExecCodeModule, (const char *, PyObject *))                     \
    X(PyObject *, Py_CompileString, (const char *, const char *, int))                     \
    X(PyObject *, PyObject_GetAttrString, (PyObject *, const char *))                      \
    X(PyObject *, PyObject_CallFunctionObjArgs, (PyObject *, ...))                         \
    X(PyObject *, PyObject_VectorcallMethod, (PyObject *, PyObject *const *, size_t,        \
                                              PyObject *))                                 \
    X(PyObject *, PyUnicode_InternFromString, (const char *))                              \
    X(PyObject *, PyFloat_FromDouble, (double))                                            \
    X(double, PyFloat_AsDouble, (PyObject *))                                              \
    X(PyObject *, PyLong_FromLong, (long))                                                 \
    X(long, PyLong_AsLong, (PyObject *))                                                   \
    X(void *, PyLong_AsVoidPtr, (PyObject *))                                              \
    X(Py_ssize_t, PyLong_AsSsize_t, (PyObject *))                                          \
    X(PyObject *, PyUnicode_FromString, (const char *))                                    \
    X(const char *, PyUnicode_AsUTF8AndSize, (PyObject *, Py_ssize_t *))                   \
    X(PyObject *, PyBytes_FromStringAndSize, (const char *, Py_ssize_t))                   \
    X(int, PyBytes_AsStringAndSize, (PyObject *, char **, Py_ssize_t *))                   \
    X(PyObject *, PyMemoryView_FromMemory, (char *, Py_ssize_t, int))                      \
    X(PyObject *, PyTuple_New, (Py_ssize_t))                                               \
    X(int, PyTuple_SetItem, (PyObject *, Py_ssize_t, PyObject *))                          \
    X(PyObject *, PySequence_GetItem, (PyObject *, Py_ssize_t))                            \
    X(Py_ssize_t, PySequence_Size, (PyObject *))                                           \
    X(int, PyObject_IsTrue, (PyObject *))                                                  \
    X(PyObject *, PyObject_Str, (PyObject *))                                              \
    X(void, Py_IncRef, (PyObject *))                                                       \
    X(void, Py_DecRef, (PyObject *))                                                       \
    X(PyObject *, PyErr_Occurred, (void))                                                  \
    X(void, PyErr_Fetch, (PyObject **, PyObject **, PyObject **))                          \
    X(void, PyErr_NormalizeException, (PyObject **, PyObject **, PyObject **))             \
    X(void, PyErr_Clear, (void))                                                           \
    X(void, PyErr_SetString, (PyObject *, const char *))                                   \
    X(PyObject *, PyCFunction_NewEx, (PyMethodDef *, PyObject *, PyObject *))              \
    X(PyObject *, PyCapsule_New, (void *, const char *, void (*)(PyObject *)))             \
    X(void *, PyCapsule_GetPointer, (PyObject *, const char *))                            \
    X(int, PyArg_ParseTuple, (PyObject *, const char *, ...))

#define PY_DECLARE(ret, name, args) static ret(*p_##name) args;
PY_API(PY_DECLARE)
static PyObject **p_PyExc_TypeError;

static int py_ready;               /* function pointers resolved */
static PyObject *py_loader;        /* the loader module (LOADER_SOURCE) */
static PyObject *py_do_step;       /* "do_step", interned: the per-step call's method name */
static char py_problem[8192];      /* why Python could not be reached, for the log */

/* ---- instances ------------------------------------------------------------------------- */
enum { MODE_INSTANTIATED, MODE_INIT, MODE_STEP, MODE_TERMINATED, MODE_ERROR };

typedef struct {
    char *instance_name;
    char *resources;
    int visible;
    int logging_on;
    fmi2CallbackFunctions cb;
    int mode;
    double time;
    PyObject *slave;       /* the HexsimSlave */
    PyObject *store;       /* its Real value store (kept alive, locked by the slave) */
    PyObject *capsule;     /* this instance for the logger function */
    PyObject *logger;      /* the Python-callable logger given to the slave */
    PyObject *strings;     /* values of the last fmi2GetString (keeps their UTF-8 alive) */
    PyObject *step_size;   /* the last step size as a Python float (reused while it holds) */
    double step_size_value;
    double *real;          /* the store's doubles, by value reference */
    size_t n_vars;
    char *kinds;           /* per value reference, see fmi_slave.py VR_KINDS */
    char **names;
} Instance;

typedef struct {
    unsigned int magic;
    PyObject *bytes;       /* the slave's pickled state */
} State;
#define STATE_MAGIC 0x48585354u /* "HXST" */
static const char SERIAL_TAG[8] = {'H', 'X', 'S', 'T', 'A', 'T', 'E', '1'};

/* ---- logging --------------------------------------------------------------------------- */
static const char *status_category(int status) {
    switch (status) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

/* The logger's message is a printf format: pass the text with '%' doubled. */
static void emit(Instance *in, int status, const char *category, const char *text) {
    if (in == NULL || in->cb.logger == NULL) {
        if (status >= fmi2Error) fprintf(stderr, "hexsim FMU: %s\n", text);
        return;
    }
    if (status == fmi2OK && !in->logging_on) return;
    size_t n = strlen(text), extra = 0;
    for (size_t i = 0; i < n; i++) extra += text[i] == '%';
    char *esc = malloc(n + extra + 1);
    if (esc == NULL) return;
    char *o = esc;
    for (size_t i = 0; i < n; i++) {
        *o++ = text[i];
        if (text[i] == '%') *o++ = '%';
    }
    *o = '\0';
    in->cb.logger(in->cb.componentEnvironment, in->instance_name ? in->instance_name : "",
                  (fmi2Status)status, category ? category : status_category(status), esc);
    free(esc);
}

static fmi2Status fail(Instance *in, const char *fmt, ...) {
    char buf[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    emit(in, fmi2Error, NULL, buf);
    return fmi2Error;
}

/* Log the pending Python exception (if any) as an error of `where`; clears it. */
static fmi2Status fail_python(Instance *in, const char *where) {
    PyObject *type = NULL, *value = NULL, *tb = NULL;
    char msg[2048];
    if (p_PyErr_Occurred() == NULL) return fail(in, "%s failed", where);
    p_PyErr_Fetch(&type, &value, &tb);
    p_PyErr_NormalizeException(&type, &value, &tb);
    PyObject *name = type ? p_PyObject_GetAttrString(type, "__name__") : NULL;
    PyObject *text = value ? p_PyObject_Str(value) : NULL;
    const char *n = name ? p_PyUnicode_AsUTF8AndSize(name, NULL) : NULL;
    const char *t = text ? p_PyUnicode_AsUTF8AndSize(text, NULL) : NULL;
    snprintf(msg, sizeof msg, "%s: %s: %s", where, n ? n : "error", t ? t : "");
    if (name) p_Py_DecRef(name);
    if (text) p_Py_DecRef(text);
    if (type) p_Py_DecRef(type);
    if (value) p_Py_DecRef(value);
    if (tb) p_Py_DecRef(tb);
    p_PyErr_Clear();
    emit(in, fmi2Error, NULL, msg);
    return fmi2Error;
}

/* The Python-callable logger handed to the slave: log(status, category, message). */
static PyObject *py_log(PyObject *self, PyObject *args) {
    int status;
    const char *category, *message;
    if (!p_PyArg_ParseTuple(args, "iss", &status, &category, &message)) return NULL;
    Instance *in = p_PyCapsule_GetPointer(self, "hexsim_fmi2.instance");
    if (in == NULL) return NULL;
    emit(in, status, category, message);
    return p_PyLong_FromLong(0);
}
static PyMethodDef py_log_def = {"hexsim_fmi2_log", py_log, HX_METH_VARARGS,
                                 "log(status, category, message) through the FMU logger"};

/* ---- finding and starting Python -------------------------------------------------------- */
#ifdef _WIN32
typedef HMODULE lib_t;
static void *lib_sym(lib_t h, const char *name) { return (void *)GetProcAddress(h, name); }
#else
typedef void *lib_t;
static void *lib_sym(lib_t h, const char *name) { return dlsym(h, name); }
#endif

static int resolve(lib_t h) {
#define PY_RESOLVE(ret, name, args)                                                        \
    p_##name = (ret(*) args)lib_sym(h, #name);                                             \
    if (p_##name == NULL) {                                                                \
        snprintf(py_problem, sizeof py_problem, "CPython function %s not found", #name);   \
        return 0;                                                                          \
    }
    PY_API(PY_RESOLVE)
    p_PyExc_TypeError = (PyObject **)lib_sym(h, "PyExc_TypeError");
    if (p_PyExc_TypeError == NULL) {
        snprintf(py_problem, sizeof py_problem, "CPython variable PyExc_TypeError not found");
        return 0;
    }
    return 1;
}

static char *read_text(const char *path) {
    FILE *f = fopen(path, "rb");
    if (f == NULL) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (buf != NULL) {
        size_t got = fread(buf, 1, (size_t)n, f);
        buf[got] = '\0';
    }
    fclose(f);
    return buf;
}

/* Value of "key=value" in the text of resources/hexsim_python.txt (a static copy) or NULL. */
static const char *hint(const char *text, const char *key) {
    static char value[4096];
    size_t k = strlen(key);
    for (const char *line = text; line && *line;) {
        const char *end = strchr(line, '\n');
        size_t n = end ? (size_t)(end - line) : strlen(line);
        if (n > k && strncmp(line, key, k) == 0 && line[k] == '=') {
            size_t m = n - k - 1;
            if (m >= sizeof value) m = sizeof value - 1;
            memcpy(value, line + k + 1, m);
            while (m && (value[m - 1] == '\r' || value[m - 1] == ' ')) m--;
            value[m] = '\0';
            return value;
        }
        line = end ? end + 1 : NULL;
    }
    return NULL;
}

static void set_env_default(const char *name, const char *value) {
#ifdef _WIN32
    if (getenv(name) == NULL) _putenv_s(name, value);
#else
    setenv(name, value, 0);
#endif
}

/* One Python per process, however many copies of this library the host has loaded (one per
 * unzipped FMU, each with its own statics) and from however many threads: the copies take turns
 * at finding or starting it, on a lock every copy can name without sharing memory. */
#ifdef _WIN32
typedef HANDLE init_lock_t;
static init_lock_t init_lock(void) {
    char name[64];
    snprintf(name, sizeof name, "Local\\hexsim_fmi2_python_%lu", GetCurrentProcessId());
    HANDLE m = CreateMutexA(NULL, FALSE, name);
    if (m != NULL) WaitForSingleObject(m, INFINITE);
    return m;
}
static void init_unlock(init_lock_t m) {
    if (m == NULL) return;
    ReleaseMutex(m);
    CloseHandle(m);
}
#else
/* an advisory lock on the host's executable: each open() is its own lock holder, also within one
 * process; the kernel releases it at close() or when the process ends (never a stale lock) */
typedef int init_lock_t;
static init_lock_t init_lock(void) {
    int fd = open("/proc/self/exe", O_RDONLY | O_CLOEXEC);
    if (fd >= 0)
        while (flock(fd, LOCK_EX) != 0 && errno == EINTR) {
        }
    return fd;
}
static void init_unlock(init_lock_t fd) {
    if (fd >= 0) close(fd);
}
#endif

static int find_or_start_python(const char *resources);

/* Python in this process, loaded and initialised if the host has none. */
static int ensure_python(const char *resources) {
    if (py_ready) return 1;
    init_lock_t lock = init_lock();
    int ok = py_ready || find_or_start_python(resources);
    init_unlock(lock);
    return ok;
}

static int find_or_start_python(const char *resources) {
    lib_t h = NULL;
    char path[4096];
    snprintf(path, sizeof path, "%s/hexsim_python.txt", resources ? resources : ".");
    char *hints = read_text(path);
#ifdef _WIN32
    for (int minor = 20; h == NULL && minor >= 8; minor--) { /* a Python host's python3X.dll */
        char dll[32];
        snprintf(dll, sizeof dll, "python3%d.dll", minor);
        h = GetModuleHandleA(dll);
    }
    if (h == NULL) h = GetModuleHandleA("python3.dll");
    if (h != NULL && GetProcAddress(h, "Py_IsInitialized") == NULL) h = NULL;
#else
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL) h = RTLD_DEFAULT;
#endif
    if (h == NULL) {
        const char *lib = getenv("HEXSIM_LIBPYTHON");
        if (lib == NULL && hints) lib = hint(hints, "libpython");
        if (lib == NULL) {
            snprintf(py_problem, sizeof py_problem,
                     "no Python in this process, and neither HEXSIM_LIBPYTHON nor %s names a "
                     "libpython to load", path);
            free(hints);
            return 0;
        }
#ifdef _WIN32
        h = LoadLibraryA(lib);
#else
        h = dlopen(lib, RTLD_NOW | RTLD_GLOBAL); /* GLOBAL: extension modules link against it */
#endif
        if (h == NULL) {
            snprintf(py_problem, sizeof py_problem, "cannot load libpython %s", lib);
            free(hints);
            return 0;
        }
    }
    if (!resolve(h)) {
        free(hints);
        return 0;
    }
    if (!p_Py_IsInitialized()) {
        /* our own interpreter: numerical libraries single-threaded before numpy loads them */
        set_env_default("OPENBLAS_NUM_THREADS", "1");
        set_env_default("OMP_NUM_THREADS", "1");
        set_env_default("MKL_NUM_THREADS", "1");
        const char *home = hints ? hint(hints, "home") : NULL;
        if (home != NULL && getenv("PYTHONHOME") == NULL) set_env_default("PYTHONHOME", home);
        p_Py_InitializeEx(0); /* 0: leave the host's signal handlers alone */
        p_PyEval_SaveThread(); /* release the GIL; every call takes it with PyGILState_Ensure */
    }
    free(hints);
    py_ready = 1;
    return 1;
}

/* Keep this library loaded for good once Python holds pointers into it (the logger's method
 * definition): a host that unloads the FMU (FMPy's simulate_fmu does) must not unmap code the
 * interpreter may still call. */
static void pin_self(void) {
    static int pinned;
    if (pinned) return;
    pinned = 1;
#ifdef _WIN32
    HMODULE h;
    GetModuleHandleExA(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS | GET_MODULE_HANDLE_EX_FLAG_PIN,
                       (LPCSTR)(void *)pin_self, &h);
#else
    Dl_info info;
    if (dladdr((void *)pin_self, &info) && info.dli_fname)
        dlopen(info.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
#endif
}

/* OpenBLAS/MKL already in the process (a Python host imported numpy): one thread. */
#ifndef _WIN32
static int limit_one(struct dl_phdr_info *info, size_t size, void *data) {
    (void)size;
    (void)data;
    const char *name = info->dlpi_name;
    if (name == NULL || (strstr(name, "openblas") == NULL && strstr(name, "mkl_rt") == NULL))
        return 0;
    void *h = dlopen(name, RTLD_NOW | RTLD_NOLOAD);
    if (h == NULL) return 0;
    static const char *setters[] = {"openblas_set_num_threads", "openblas_set_num_threads64_",
                                    "scipy_openblas_set_num_threads",
                                    "scipy_openblas_set_num_threads64_", "MKL_Set_Num_Threads"};
    for (size_t i = 0; i < sizeof setters / sizeof *setters; i++) {
        void (*f)(int) = (void (*)(int))dlsym(h, setters[i]);
        if (f != NULL) f(1);
    }
    dlclose(h);
    return 0;
}
static void limit_blas_threads(void) { dl_iterate_phdr(limit_one, NULL); }
#else
static void limit_blas_threads(void) {}
#endif

/* The loader: import the slave module from resources, instantiate its slave, bind it. */
static const char LOADER_SOURCE[] =
    "import importlib, inspect, os, sys, threading\n"
    "lock = threading.Lock()  # one instantiation at a time: imports and sys.modules changes\n"
    "def code_of(folder):\n"
    "    try:\n"
    "        with open(os.path.join(folder, 'hexsim_code.txt')) as f:\n"
    "            return f.read()\n"
    "    except OSError:\n"
    "        return None\n"
    "def forget_foreign(resources, name):\n"
    "    # a slave module of this name imported from another FMU's folder that is gone (FMPy\n"
    "    # deletes an FMU's folder after its run) or holds other code (another build of the same\n"
    "    # package): forget it and every module of that folder, so that this FMU imports its own\n"
    "    # copy. The same code in a folder still there stays shared (live instances use it).\n"
    "    f = getattr(sys.modules.get(name), '__file__', None)\n"
    "    if f is None:\n"
    "        return\n"
    "    other = os.path.dirname(f)\n"
    "    if os.path.realpath(other) == os.path.realpath(resources):\n"
    "        return\n"
    "    code = code_of(other)\n"
    "    if code is not None and code == code_of(resources):\n"
    "        return\n"
    "    inside = os.path.join(other, '')\n"
    "    for key, m in list(sys.modules.items()):\n"
    "        mf = getattr(m, '__file__', None)\n"
    "        if isinstance(mf, str) and mf.startswith(inside):\n"
    "            del sys.modules[key]\n"
    "    sys.path[:] = [e for e in sys.path if os.path.normpath(e) != os.path.normpath(other)]\n"
    "    importlib.invalidate_caches()\n"
    "def load(resources, instance_name, visible, logger):\n"
    "    with lock:\n"
    "        return load_locked(resources, instance_name, visible, logger)\n"
    "def load_locked(resources, instance_name, visible, logger):\n"
    "    with open(resources + '/slavemodule.txt') as f:\n"
    "        name = f.read().strip()\n"
    "    forget_foreign(resources, name)\n"
    "    if resources not in sys.path:\n"
    "        sys.path.insert(0, resources)\n"
    "    module = importlib.import_module(name)\n"
    "    from pythonfmu import Fmi2Slave\n"
    "    found = [c for c in vars(module).values() if inspect.isclass(c)\n"
    "             and issubclass(c, Fmi2Slave) and not inspect.isabstract(c)]\n"
    "    if not found:\n"
    "        raise TypeError(f'no Fmi2Slave class in {module.__name__}')\n"
    "    cls = max(found, key=lambda c: len(c.__mro__))\n"
    "    if not hasattr(cls, '_fmi_bind'):\n"
    "        raise TypeError(f'{cls.__name__} is not a HexsimSlave: this runtime serves only '\n"
    "                        'hexsim_common.fmi_slave.HexsimSlave subclasses')\n"
    "    slave = cls(instance_name=instance_name, resources=resources, visible=visible,\n"
    "                logger=None)\n"
    "    return (slave, *slave._fmi_bind(logger))\n";

static int ensure_loader(Instance *in) {
    if (py_loader != NULL) return 1;
    PyObject *code = p_Py_CompileString(LOADER_SOURCE, "<hexsim_fmi2 loader>", HX_Py_file_input);
    if (code == NULL) return fail_python(in, "fmi2Instantiate (runtime loader)"), 0;
    py_loader = p_PyImport_ExecCodeModule("_hexsim_fmi2_loader", code);
    p_Py_DecRef(code);
    if (py_loader == NULL) return fail_python(in, "fmi2Instantiate (runtime loader)"), 0;
    py_do_step = p_PyUnicode_InternFromString("do_step"); /* kept for the process's life */
    if (py_do_step == NULL) return fail_python(in, "fmi2Instantiate (runtime loader)"), 0;
    return 1;
}

static void unbind(Instance *in) {
    if (in->slave != NULL) {
        PyObject *m = p_PyObject_GetAttrString(in->slave, "_fmi_unbind");
        PyObject *r = m ? p_PyObject_CallFunctionObjArgs(m, NULL) : NULL;
        if (r) p_Py_DecRef(r);
        if (m) p_Py_DecRef(m);
        p_PyErr_Clear();
    }
    PyObject **refs[] = {&in->slave,   &in->store,   &in->logger,
                         &in->capsule, &in->strings, &in->step_size};
    for (size_t i = 0; i < sizeof refs / sizeof *refs; i++) {
        if (*refs[i]) p_Py_DecRef(*refs[i]);
        *refs[i] = NULL;
    }
    if (in->names) {
        for (size_t i = 0; i < in->n_vars; i++) free(in->names[i]);
        free(in->names);
    }
    free(in->kinds);
    in->names = NULL;
    in->kinds = NULL;
    in->real = NULL;
    in->n_vars = 0;
}

/* Instantiate the slave (GIL held). _fmi_bind returns (store, address, kinds, names). */
static int load_slave(Instance *in) {
    if (!ensure_loader(in)) return 0;
    PyObject *load = p_PyObject_GetAttrString(py_loader, "load");
    PyObject *res = p_PyUnicode_FromString(in->resources);
    PyObject *name = p_PyUnicode_FromString(in->instance_name);
    PyObject *vis = p_PyLong_FromLong(in->visible);
    in->capsule = p_PyCapsule_New(in, "hexsim_fmi2.instance", NULL);
    in->logger = in->capsule ? p_PyCFunction_NewEx(&py_log_def, in->capsule, NULL) : NULL;
    PyObject *out = (load && res && name && vis && in->logger)
                        ? p_PyObject_CallFunctionObjArgs(load, res, name, vis, in->logger, NULL)
                        : NULL;
    PyObject *tmp[] = {load, res, name, vis};
    for (size_t i = 0; i < 4; i++)
        if (tmp[i]) p_Py_DecRef(tmp[i]);
    if (out == NULL) {
        fail_python(in, "fmi2Instantiate");
        unbind(in);
        return 0;
    }
    in->slave = p_PySequence_GetItem(out, 0);
    in->store = p_PySequence_GetItem(out, 1);
    PyObject *addr = p_PySequence_GetItem(out, 2);
    PyObject *kinds = p_PySequence_GetItem(out, 3);
    PyObject *names = p_PySequence_GetItem(out, 4);
    p_Py_DecRef(out);
    int ok = in->slave && in->store && addr && kinds && names;
    if (ok) {
        in->real = (double *)p_PyLong_AsVoidPtr(addr);
        char *k = NULL;
        Py_ssize_t nk = 0;
        ok = p_PyBytes_AsStringAndSize(kinds, &k, &nk) == 0 && p_PySequence_Size(names) == nk;
        if (ok) {
            in->n_vars = (size_t)nk;
            in->kinds = malloc((size_t)nk + 1);
            in->names = calloc((size_t)nk + 1, sizeof(char *));
            ok = in->kinds && in->names;
            if (ok) memcpy(in->kinds, k, (size_t)nk);
            for (Py_ssize_t i = 0; ok && i < nk; i++) {
                PyObject *s = p_PySequence_GetItem(names, i);
                const char *u = s ? p_PyUnicode_AsUTF8AndSize(s, NULL) : NULL;
                in->names[i] = strdup(u ? u : "?");
                if (s) p_Py_DecRef(s);
            }
        }
    }
    if (addr) p_Py_DecRef(addr);
    if (kinds) p_Py_DecRef(kinds);
    if (names) p_Py_DecRef(names);
    if (!ok) {
        fail_python(in, "fmi2Instantiate (binding the slave)");
        unbind(in);
        return 0;
    }
    limit_blas_threads();
    return 1;
}

/* "file:///a/b%20c/resources" -> "/a/b c/resources" (malloc'ed). */
static char *uri_to_path(const char *uri) {
    if (uri == NULL) return strdup(".");
    const char *p = uri;
    if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
    else if (strncmp(p, "file:///", 8) == 0) p += 7;
    else if (strncmp(p, "file:/", 6) == 0) p += 5;
#ifdef _WIN32
    if (p[0] == '/' && p[1] && p[2] == ':') p++; /* /C:/... */
#endif
    char *out = malloc(strlen(p) + 1), *o = out;
    if (out == NULL) return NULL;
    for (; *p; p++) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            *o++ = (char)strtol(hex, NULL, 16);
            p += 2;
        } else {
            *o++ = *p;
        }
    }
    *o = '\0';
    size_t n = strlen(out);
    while (n > 1 && (out[n - 1] == '/' || out[n - 1] == '\\')) out[--n] = '\0';
    return out;
}

/* ---- calls into the slave ---------------------------------------------------------------- */
/* slave.<method>(*args) -> result or NULL (error logged). GIL held. */
static PyObject *call(Instance *in, const char *where, const char *method, PyObject *a,
                      PyObject *b) {
    PyObject *m = p_PyObject_GetAttrString(in->slave, method);
    PyObject *r = NULL;
    if (m != NULL) r = p_PyObject_CallFunctionObjArgs(m, a, b, NULL);
    if (m) p_Py_DecRef(m);
    if (r == NULL) fail_python(in, where);
    return r;
}

/* A method returning True (ok) / False (failed, message logged by the slave). */
static fmi2Status call_bool(Instance *in, const char *where, const char *method, PyObject *a,
                            PyObject *b) {
    PyObject *r = call(in, where, method, a, b);
    if (r == NULL) return fmi2Error;
    int ok = p_PyObject_IsTrue(r);
    p_Py_DecRef(r);
    if (ok < 0) return fail_python(in, where);
    return ok ? fmi2OK : fmi2Error;
}

#define GUARD(where)                                                                       \
    Instance *in = (Instance *)c;                                                          \
    if (in == NULL) return fmi2Error;                                                      \
    if (in->slave == NULL) return fail(in, "%s: the instance has no slave", where);

static int is_real(char k) { return k == 'r' || k == 'i' || k == 'p'; }

/* ---- FMI 2.0 API ------------------------------------------------------------------------- */
HX_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
HX_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

HX_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                        fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                        const fmi2CallbackFunctions *functions,
                                        fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuGUID;
    Instance *in = calloc(1, sizeof(Instance));
    if (in == NULL) return NULL;
    in->instance_name = strdup(instanceName ? instanceName : "");
    in->resources = uri_to_path(fmuResourceLocation);
    in->visible = visible;
    in->logging_on = loggingOn;
    if (functions) in->cb = *functions;
    in->mode = MODE_INSTANTIATED;
    if (fmuType != fmi2CoSimulation) {
        fail(in, "fmi2Instantiate: this FMU supports co-simulation only");
        goto fail;
    }
    pin_self();
    if (!ensure_python(in->resources)) {
        fail(in, "fmi2Instantiate: %s", py_problem);
        goto fail;
    }
    PyGILState_STATE g = p_PyGILState_Ensure();
    int ok = load_slave(in);
    p_PyGILState_Release(g);
    if (ok) return in;
fail:
    free(in->instance_name);
    free(in->resources);
    free(in);
    return NULL;
}

HX_EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (in == NULL) return;
    if (py_ready) {
        PyGILState_STATE g = p_PyGILState_Ensure();
        unbind(in);
        p_PyGILState_Release(g);
    }
    free(in->instance_name);
    free(in->resources);
    free(in);
}

HX_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                                         const fmi2String categories[]) {
    (void)n;
    (void)categories;
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    in->logging_on = loggingOn;
    return fmi2OK;
}

HX_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                         fmi2Real tolerance, fmi2Real startTime,
                                         fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    GUARD("fmi2SetupExperiment")
    (void)toleranceDefined;
    (void)tolerance;
    in->time = startTime;
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *t0 = p_PyFloat_FromDouble(startTime);
    PyObject *t1 = p_PyFloat_FromDouble(stopTimeDefined ? stopTime : (double)NAN);
    PyObject *r = call(in, "fmi2SetupExperiment", "_fmi_setup_experiment", t0, t1);
    p_Py_DecRef(t0);
    p_Py_DecRef(t1);
    if (r) p_Py_DecRef(r);
    p_PyGILState_Release(g);
    return r ? fmi2OK : fmi2Error;
}

HX_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    GUARD("fmi2EnterInitializationMode")
    if (in->mode != MODE_INSTANTIATED)
        return fail(in, "fmi2EnterInitializationMode: only allowed once, after instantiation");
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *r = call(in, "fmi2EnterInitializationMode", "enter_initialization_mode", NULL, NULL);
    if (r) p_Py_DecRef(r);
    p_PyGILState_Release(g);
    if (r == NULL) return in->mode = MODE_ERROR, fmi2Error;
    in->mode = MODE_INIT;
    return fmi2OK;
}

HX_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    GUARD("fmi2ExitInitializationMode")
    if (in->mode != MODE_INIT)
        return fail(in, "fmi2ExitInitializationMode: not in initialisation mode");
    PyGILState_STATE g = p_PyGILState_Ensure();
    fmi2Status st =
        call_bool(in, "fmi2ExitInitializationMode", "exit_initialization_mode", NULL, NULL);
    p_PyGILState_Release(g);
    limit_blas_threads(); /* libraries the set-up loaded (e.g. scipy's own OpenBLAS) */
    in->mode = st == fmi2OK ? MODE_STEP : MODE_ERROR;
    return st;
}

HX_EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    GUARD("fmi2Terminate")
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *r = call(in, "fmi2Terminate", "terminate", NULL, NULL);
    if (r) p_Py_DecRef(r);
    p_PyGILState_Release(g);
    in->mode = MODE_TERMINATED;
    return r ? fmi2OK : fmi2Error;
}

HX_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    GUARD("fmi2Reset")
    PyGILState_STATE g = p_PyGILState_Ensure();
    unbind(in);
    int ok = load_slave(in);
    p_PyGILState_Release(g);
    in->mode = ok ? MODE_INSTANTIATED : MODE_ERROR;
    return ok ? fmi2OK : fmi2Error;
}

/* -- Real: straight between the caller's array and the slave's store (no Python, no GIL) -- */
static fmi2Status bad_vr(Instance *in, const char *where, fmi2ValueReference r, const char *why) {
    if (r >= in->n_vars) return fail(in, "%s: unknown value reference %u", where, r);
    return fail(in, "%s: '%s' (value reference %u) %s", where, in->names[r], r, why);
}

HX_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 fmi2Real value[]) {
    GUARD("fmi2GetReal")
    const double *store = in->real;
    for (size_t i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        if (r >= in->n_vars || !is_real(in->kinds[r]))
            return bad_vr(in, "fmi2GetReal", r, "is not a Real");
        value[i] = store[r];
    }
    return fmi2OK;
}

HX_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                 const fmi2Real value[]) {
    GUARD("fmi2SetReal")
    int before_step = in->mode == MODE_INSTANTIATED || in->mode == MODE_INIT;
    for (size_t i = 0; i < nvr; i++) {
        fmi2ValueReference r = vr[i];
        char k = r < in->n_vars ? in->kinds[r] : 0;
        if (k == 'i' || (k == 'p' && before_step)) continue;
        if (k == 'p') return bad_vr(in, "fmi2SetReal", r, "is a fixed parameter: set it before "
                                                          "fmi2ExitInitializationMode");
        return bad_vr(in, "fmi2SetReal", r, is_real(k) ? "cannot be set (output, local or "
                                                         "constant)" : "is not a Real");
    }
    double *store = in->real;
    for (size_t i = 0; i < nvr; i++) store[vr[i]] = value[i];
    return fmi2OK;
}

/* -- Integer / Boolean / String: one Python call with memoryviews over the arrays --------- */
static fmi2Status int_like(Instance *in, const char *where, const char *method,
                           const fmi2ValueReference vr[], size_t nvr, void *values, int write) {
    if (nvr == 0) return fmi2OK;
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *v = p_PyMemoryView_FromMemory((char *)vr, (Py_ssize_t)(nvr * sizeof *vr),
                                            HX_PyBUF_READ);
    PyObject *x = p_PyMemoryView_FromMemory((char *)values, (Py_ssize_t)(nvr * sizeof(int)),
                                            write ? HX_PyBUF_WRITE : HX_PyBUF_READ);
    PyObject *r = (v && x) ? call(in, where, method, v, x) : NULL;
    if (v == NULL || x == NULL) fail_python(in, where);
    if (v) p_Py_DecRef(v);
    if (x) p_Py_DecRef(x);
    if (r) p_Py_DecRef(r);
    p_PyGILState_Release(g);
    return r ? fmi2OK : fmi2Error;
}

HX_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                    fmi2Integer value[]) {
    GUARD("fmi2GetInteger")
    return int_like(in, "fmi2GetInteger", "_fmi_get_integer", vr, nvr, value, 1);
}
HX_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                    const fmi2Integer value[]) {
    GUARD("fmi2SetInteger")
    return int_like(in, "fmi2SetInteger", "_fmi_set_integer", vr, nvr, (void *)value, 0);
}
HX_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                    fmi2Boolean value[]) {
    GUARD("fmi2GetBoolean")
    return int_like(in, "fmi2GetBoolean", "_fmi_get_boolean", vr, nvr, value, 1);
}
HX_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                    const fmi2Boolean value[]) {
    GUARD("fmi2SetBoolean")
    return int_like(in, "fmi2SetBoolean", "_fmi_set_boolean", vr, nvr, (void *)value, 0);
}

HX_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   fmi2String value[]) {
    GUARD("fmi2GetString")
    if (nvr == 0) return fmi2OK;
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *v = p_PyMemoryView_FromMemory((char *)vr, (Py_ssize_t)(nvr * sizeof *vr),
                                            HX_PyBUF_READ);
    PyObject *r = v ? call(in, "fmi2GetString", "_fmi_get_string", v, NULL) : NULL;
    if (v) p_Py_DecRef(v);
    fmi2Status st = r ? fmi2OK : fmi2Error;
    if (r != NULL) {
        if (p_PySequence_Size(r) != (Py_ssize_t)nvr) {
            st = fail(in, "fmi2GetString: the slave returned a wrong number of strings");
        } else {
            for (size_t i = 0; i < nvr && st == fmi2OK; i++) {
                PyObject *s = p_PySequence_GetItem(r, (Py_ssize_t)i);
                value[i] = s ? p_PyUnicode_AsUTF8AndSize(s, NULL) : NULL;
                if (s) p_Py_DecRef(s); /* r holds it */
                if (value[i] == NULL) st = fail_python(in, "fmi2GetString");
            }
        }
        if (in->strings) p_Py_DecRef(in->strings);
        in->strings = r; /* keeps the UTF-8 buffers valid until the next call */
    }
    p_PyGILState_Release(g);
    return st;
}

HX_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2String value[]) {
    GUARD("fmi2SetString")
    if (nvr == 0) return fmi2OK;
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *v = p_PyMemoryView_FromMemory((char *)vr, (Py_ssize_t)(nvr * sizeof *vr),
                                            HX_PyBUF_READ);
    PyObject *t = p_PyTuple_New((Py_ssize_t)nvr);
    int ok = v && t;
    for (size_t i = 0; ok && i < nvr; i++) {
        PyObject *s = p_PyUnicode_FromString(value[i] ? value[i] : "");
        ok = s && p_PyTuple_SetItem(t, (Py_ssize_t)i, s) == 0;
    }
    PyObject *r = ok ? call(in, "fmi2SetString", "_fmi_set_string", v, t) : NULL;
    if (!ok) fail_python(in, "fmi2SetString");
    if (v) p_Py_DecRef(v);
    if (t) p_Py_DecRef(t);
    if (r) p_Py_DecRef(r);
    p_PyGILState_Release(g);
    return r ? fmi2OK : fmi2Error;
}

/* -- stepping ------------------------------------------------------------------------------ */
HX_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                fmi2Real communicationStepSize,
                                fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    GUARD("fmi2DoStep")
    (void)noSetFMUStatePriorToCurrentPoint;
    if (in->mode != MODE_STEP) {
        if (in->mode == MODE_ERROR)
            return fail(in, "fmi2DoStep: the FMU is in error after an earlier failure");
        return fail(in, "fmi2DoStep: call fmi2ExitInitializationMode first");
    }
    /* slave.do_step(t, h) by one vectorcall of the interned name: no bound method, no argument
     * tuple; an instance attribute do_step (a wrapper put there, e.g. a timer) is still found */
    PyGILState_STATE g = p_PyGILState_Ensure();
    if (in->step_size == NULL || in->step_size_value != communicationStepSize) {
        if (in->step_size) p_Py_DecRef(in->step_size);
        in->step_size = p_PyFloat_FromDouble(communicationStepSize);
        in->step_size_value = communicationStepSize;
    }
    PyObject *t = p_PyFloat_FromDouble(currentCommunicationPoint);
    PyObject *args[4] = {NULL, in->slave, t, in->step_size}; /* args[0]: free for the callee */
    PyObject *r = (t && in->step_size)
                      ? p_PyObject_VectorcallMethod(py_do_step, args + 1,
                                                    3 | HX_PY_VECTORCALL_ARGUMENTS_OFFSET, NULL)
                      : NULL;
    if (t) p_Py_DecRef(t);
    int ok = r ? p_PyObject_IsTrue(r) : -1;
    if (r) p_Py_DecRef(r);
    fmi2Status st = ok > 0 ? fmi2OK : ok == 0 ? fmi2Error : fail_python(in, "fmi2DoStep");
    p_PyGILState_Release(g);
    if (st == fmi2OK) in->time = currentCommunicationPoint + communicationStepSize;
    else in->mode = MODE_ERROR;
    return st;
}

HX_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    GUARD("fmi2CancelStep")
    return fail(in, "fmi2CancelStep: steps are synchronous; nothing to cancel");
}

HX_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    Instance *in = (Instance *)c;
    return in ? fmi2Discard : fmi2Error; /* no asynchronous step: no status to report */
}
HX_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = in->time;
    return fmi2OK;
}
HX_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                          fmi2Integer *value) {
    (void)s;
    (void)value;
    return c ? fmi2Discard : fmi2Error;
}
HX_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                          fmi2Boolean *value) {
    Instance *in = (Instance *)c;
    if (in == NULL) return fmi2Error;
    if (s != fmi2Terminated) return fmi2Discard;
    *value = fmi2False; /* the FMU never ends a simulation by itself */
    return fmi2OK;
}
HX_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                         fmi2String *value) {
    (void)s;
    (void)value;
    return c ? fmi2Discard : fmi2Error;
}

/* -- FMU state: the slave's pickled state (bytes), serialised as tag + length + bytes ------ */
static void drop_state(State *s) {
    if (s->bytes) p_Py_DecRef(s->bytes);
    s->bytes = NULL;
}

HX_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    GUARD("fmi2GetFMUstate")
    if (FMUstate == NULL) return fail(in, "fmi2GetFMUstate: FMUstate is NULL");
    State *s = (State *)*FMUstate;
    if (s != NULL && s->magic != STATE_MAGIC)
        return fail(in, "fmi2GetFMUstate: *FMUstate is not a state of this FMU");
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *b = call(in, "fmi2GetFMUstate", "_fmi_get_state", NULL, NULL);
    if (b != NULL) {
        if (s == NULL) s = calloc(1, sizeof(State));
        if (s != NULL) {
            drop_state(s);
            s->magic = STATE_MAGIC;
            s->bytes = b;
            *FMUstate = s;
        } else {
            p_Py_DecRef(b);
        }
    }
    p_PyGILState_Release(g);
    if (b != NULL && s == NULL) return fail(in, "fmi2GetFMUstate: out of memory");
    return b ? fmi2OK : fmi2Error;
}

HX_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    GUARD("fmi2SetFMUstate")
    State *s = (State *)FMUstate;
    if (s == NULL || s->magic != STATE_MAGIC || s->bytes == NULL)
        return fail(in, "fmi2SetFMUstate: not a state of this FMU");
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *r = call(in, "fmi2SetFMUstate", "_fmi_set_state", s->bytes, NULL);
    int initialized = r ? p_PyObject_IsTrue(r) : 0;
    if (r) p_Py_DecRef(r);
    p_PyGILState_Release(g);
    if (r == NULL) return fmi2Error;
    in->mode = initialized ? MODE_STEP : MODE_INSTANTIATED;
    return fmi2OK;
}

HX_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    GUARD("fmi2FreeFMUstate")
    if (FMUstate == NULL || *FMUstate == NULL) return fmi2OK;
    State *s = (State *)*FMUstate;
    if (s->magic != STATE_MAGIC) return fail(in, "fmi2FreeFMUstate: not a state of this FMU");
    PyGILState_STATE g = p_PyGILState_Ensure();
    drop_state(s);
    p_PyGILState_Release(g);
    s->magic = 0;
    free(s);
    *FMUstate = NULL;
    return fmi2OK;
}

HX_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                                size_t *size) {
    GUARD("fmi2SerializedFMUstateSize")
    State *s = (State *)FMUstate;
    if (s == NULL || s->magic != STATE_MAGIC)
        return fail(in, "fmi2SerializedFMUstateSize: not a state of this FMU");
    char *p;
    Py_ssize_t n;
    PyGILState_STATE g = p_PyGILState_Ensure();
    int bad = p_PyBytes_AsStringAndSize(s->bytes, &p, &n);
    p_PyGILState_Release(g);
    if (bad) return fail(in, "fmi2SerializedFMUstateSize: unreadable state");
    *size = sizeof SERIAL_TAG + 8 + (size_t)n;
    return fmi2OK;
}

HX_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                           fmi2Byte serializedState[], size_t size) {
    GUARD("fmi2SerializeFMUstate")
    State *s = (State *)FMUstate;
    if (s == NULL || s->magic != STATE_MAGIC)
        return fail(in, "fmi2SerializeFMUstate: not a state of this FMU");
    char *p;
    Py_ssize_t n;
    PyGILState_STATE g = p_PyGILState_Ensure();
    int bad = p_PyBytes_AsStringAndSize(s->bytes, &p, &n);
    if (!bad && size >= sizeof SERIAL_TAG + 8 + (size_t)n) {
        unsigned long long len = (unsigned long long)n;
        memcpy(serializedState, SERIAL_TAG, sizeof SERIAL_TAG);
        for (int i = 0; i < 8; i++) serializedState[8 + i] = (fmi2Byte)((len >> (8 * i)) & 0xff);
        memcpy(serializedState + 16, p, (size_t)n);
    }
    p_PyGILState_Release(g);
    if (bad) return fail(in, "fmi2SerializeFMUstate: unreadable state");
    if (size < sizeof SERIAL_TAG + 8 + (size_t)n)
        return fail(in, "fmi2SerializeFMUstate: buffer of %zu bytes, %zu needed", size,
                    sizeof SERIAL_TAG + 8 + (size_t)n);
    return fmi2OK;
}

HX_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                             size_t size, fmi2FMUstate *FMUstate) {
    GUARD("fmi2DeSerializeFMUstate")
    if (size < 16 || memcmp(serializedState, SERIAL_TAG, sizeof SERIAL_TAG) != 0)
        return fail(in, "fmi2DeSerializeFMUstate: not a serialised state of a hexsim FMU");
    unsigned long long len = 0;
    for (int i = 0; i < 8; i++) len |= (unsigned long long)(unsigned char)serializedState[8 + i]
                                       << (8 * i);
    if (len != size - 16)
        return fail(in, "fmi2DeSerializeFMUstate: %zu bytes given, the state says %llu", size - 16,
                    len);
    PyGILState_STATE g = p_PyGILState_Ensure();
    PyObject *b = p_PyBytes_FromStringAndSize(serializedState + 16, (Py_ssize_t)len);
    State *s = b ? calloc(1, sizeof(State)) : NULL;
    if (s != NULL) {
        s->magic = STATE_MAGIC;
        s->bytes = b;
    } else if (b != NULL) {
        p_Py_DecRef(b);
    }
    p_PyGILState_Release(g);
    if (s == NULL) return fail(in, "fmi2DeSerializeFMUstate: out of memory");
    *FMUstate = s;
    return fmi2OK;
}

/* -- not provided (the model description declares none of these) -------------------------- */
HX_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                                  size_t nu, const fmi2ValueReference z[],
                                                  size_t nz, const fmi2Real du[], fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)du, (void)dz;
    GUARD("fmi2GetDirectionalDerivative")
    return fail(in, "fmi2GetDirectionalDerivative: not provided by this FMU");
}
HX_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                 size_t nvr, const fmi2Integer order[],
                                                 const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    GUARD("fmi2SetRealInputDerivatives")
    return fail(in, "fmi2SetRealInputDerivatives: not provided by this FMU");
}
HX_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                  size_t nvr, const fmi2Integer order[],
                                                  fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    GUARD("fmi2GetRealOutputDerivatives")
    return fail(in, "fmi2GetRealOutputDerivatives: not provided by this FMU");
}

/* ---- host calls: fmi2SetReal/fmi2DoStep/fmi2GetReal as Python callables ------------------ */
/* Not part of FMI: for a Python host (hexsim's master) that would otherwise call these three
 * through ctypes (~0.5-1 us per call in argument conversion and GIL hand-over). The callables
 * run with the host's GIL held and call the FMI functions above, checks included; the host
 * keeps the instance and the arrays alive while it uses them (see orchestrator/cosim). */
typedef struct {
    fmi2Component c;
    const fmi2ValueReference *in_vr, *out_vr;
    size_t n_in, n_out;
    fmi2Real *u;              /* the inputs' values */
    const ptrdiff_t *src;     /* if not NULL: u[i] = signals[src[i]] before each fmi2SetReal */
    const fmi2Real *signals;
    fmi2Real *y;              /* where the outputs go */
} HostCalls;
#define HOST_CAPSULE "hexsim_fmi2.host_calls"

static PyObject *host_set(PyObject *self, PyObject *unused) {
    (void)unused;
    HostCalls *h = p_PyCapsule_GetPointer(self, HOST_CAPSULE);
    if (h == NULL) return NULL;
    if (h->src != NULL)
        for (size_t i = 0; i < h->n_in; i++) h->u[i] = h->signals[h->src[i]];
    return p_PyLong_FromLong(fmi2SetReal(h->c, h->in_vr, h->n_in, h->u));
}
static PyObject *host_get(PyObject *self, PyObject *unused) {
    (void)unused;
    HostCalls *h = p_PyCapsule_GetPointer(self, HOST_CAPSULE);
    return h ? p_PyLong_FromLong(fmi2GetReal(h->c, h->out_vr, h->n_out, h->y)) : NULL;
}
/* step(t, h) -> fmi2DoStep(c, t, h, fmi2True) */
static PyObject *host_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    HostCalls *h = p_PyCapsule_GetPointer(self, HOST_CAPSULE);
    if (h == NULL) return NULL;
    if (nargs != 2) {
        p_PyErr_SetString(*p_PyExc_TypeError, "do_step(t, h) takes exactly 2 arguments");
        return NULL;
    }
    double t = p_PyFloat_AsDouble(args[0]), dt = p_PyFloat_AsDouble(args[1]);
    if ((t == -1.0 || dt == -1.0) && p_PyErr_Occurred()) return NULL;
    return p_PyLong_FromLong(fmi2DoStep(h->c, t, dt, fmi2True));
}
static PyMethodDef host_defs[3] = {
    {"fmi2SetReal", host_set, HX_METH_NOARGS, "set_real() -> fmi2SetReal(inputs) status"},
    {"fmi2DoStep", (PyObject * (*)(PyObject *, PyObject *))(void (*)(void))host_step,
     HX_METH_FASTCALL, "step(t, h) -> fmi2DoStep(t, h, fmi2True) status"},
    {"fmi2GetReal", host_get, HX_METH_NOARGS, "get_real() -> fmi2GetReal(outputs) status"},
};
static void host_free(PyObject *capsule) { free(p_PyCapsule_GetPointer(capsule, HOST_CAPSULE)); }

/* (set_real, step, get_real) bound to instance c and the host's arrays (src NULL: u holds the
 * inputs; else set_real first gathers u[i] = signals[src[i]]); call with the GIL held
 * (ctypes.PyDLL, restype py_object). NULL with a Python exception on failure. */
HX_EXPORT PyObject *hexsim_fmi2_host_calls(fmi2Component c, const fmi2ValueReference *in_vr,
                                           size_t n_in, fmi2Real *u, const ptrdiff_t *src,
                                           const fmi2Real *signals,
                                           const fmi2ValueReference *out_vr, size_t n_out,
                                           fmi2Real *y) {
    if (!py_ready || c == NULL) return NULL;
    HostCalls *h = malloc(sizeof *h);
    if (h == NULL) return NULL;
    *h = (HostCalls){c, in_vr, out_vr, n_in, n_out, u, src, signals, y};
    PyObject *cap = p_PyCapsule_New(h, HOST_CAPSULE, host_free);
    if (cap == NULL) {
        free(h);
        return NULL;
    }
    PyObject *out = p_PyTuple_New(3);
    for (int i = 0; out && i < 3; i++) {
        PyObject *f = p_PyCFunction_NewEx(&host_defs[i], cap, NULL);
        if (f == NULL || p_PyTuple_SetItem(out, i, f) != 0) {
            p_Py_DecRef(out);
            out = NULL;
        }
    }
    p_Py_DecRef(cap); /* the functions hold it */
    return out;
}
