/*
 * The binary of every Python FMU of this project (binaries/linux64/<modelIdentifier>.so).
 *
 * pythonfmu's prebuilt binary (shipped beside this one as libpythonfmu-export.so) runs the
 * unit's Python code, but it expects a Python interpreter already in the process: it is
 * not linked against libpython, and it starts the interpreter with whatever home the
 * host's PATH suggests. This shim makes the FMU load in any FMI host, and never crash it:
 *
 *   1. fmi2Instantiate refuses, with one line on stderr and to the logger and NULL, a Model
 *      Exchange request (these FMUs are co-simulation only), a resource location that is
 *      not a file URI (file:///..., file:/...), and a GUID other than the FMU's (recorded
 *      in resources/msds_python_runtime.txt from its modelDescription.xml).
 *   2. On the first instantiation in the process it reads that record, written by
 *      `msds build`: the Python version, libpython, the Python home and the folders that
 *      provide numpy; MSDS_FMU_PYTHON and MSDS_FMU_PACKAGES relocate them (see
 *      python_runtime.c for which Python is used: the process's own if it holds one).
 *   3. It imports the FMU's slave module; if that fails, fmi2Instantiate returns NULL and
 *      one line on stderr (and to the logger) names the missing module, the Python and
 *      the folders searched.
 *   4. It loads pythonfmu's binary with RTLD_LOCAL and forwards every FMI call to it.
 *
 * Direct values: a unit registers its value array (msds_register_values, from its slave's
 * constructor, during fmi2Instantiate); fmi2GetReal of Real variables and fmi2SetReal of
 * finite Real inputs are then copies in C, without entering Python (pythonfmu's calls
 * cost ~10 us each); anything else (parameters, refusals, NaN) goes to the slave as before.
 *
 * Locks (every FMU of the project in a process has its own copy of this binary):
 *   - the process lock (msds_fmi2_process_lock, in libmsds_fmi2_process.so beside this
 *     binary, loaded RTLD_GLOBAL so that every copy finds the first one loaded) serialises
 *     every fmi2Instantiate (its checks, the start of Python, pythonfmu's instantiation)
 *     across all copies; g_request, g_state, g_message, g_own_interpreter, `py` and
 *     `inner` are written only under it, and g_state (0 = not started, 1 = ready,
 *     -1 = failed) is published last with a release store: a thread that reads 1 with an
 *     acquire load may use the others without a lock;
 *   - g_direct_lock guards the direct-value list and its nodes: it is held while a node is
 *     looked up and its values copied, and while one is added or unlinked and freed.
 *
 * It keeps one Python thread state per host thread (pythonfmu would create and destroy
 * one in every call), returns fmi2Error instead of pythonfmu's fmi2Fatal when the unit
 * reported an error of its own instance (fmus/slave.py), and at process exit releases
 * pythonfmu's interpreter state before pythonfmu's exit code frees it and then writes
 * into it (release_at_exit). Python symbols are
 * resolved with dlsym only, so the shim itself loads without Python; Python.h is used
 * for the types.
 */
#define _GNU_SOURCE
#include "python_runtime.h"

#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define INNER_BINARY "libpythonfmu-export.so"
#define PROCESS_LOCK_BINARY "libmsds_fmi2_process.so"
#define PROCESS_LOCK_SYMBOL "msds_fmi2_process_lock"

/* ------------------------------------------------------------------------------------ */
/* pythonfmu's binary: the forwarded functions                                         */

#define FMI2_FUNCTIONS(X)                                                                     \
    X(SetDebugLogging) X(Instantiate) X(FreeInstance) X(SetupExperiment)                      \
    X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) X(Reset) X(GetReal)     \
    X(GetInteger) X(GetBoolean) X(GetString) X(SetReal) X(SetInteger) X(SetBoolean)           \
    X(SetString) X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize)      \
    X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative)                   \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep) X(CancelStep)            \
    X(GetStatus) X(GetRealStatus) X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

static struct {
#define SLOT(name) fmi2##name##TYPE *name;
    FMI2_FUNCTIONS(SLOT)
#undef SLOT
    void (*finalize)(void);
} inner;

/* ------------------------------------------------------------------------------------ */
/* State of this binary (one copy per FMU file loaded); see "Locks" above               */

static pthread_mutex_t g_own_lock = PTHREAD_MUTEX_INITIALIZER; /* if no process lock */
static pthread_mutex_t *g_process_lock;
static pthread_once_t g_process_lock_once = PTHREAD_ONCE_INIT;
static atomic_int g_state;
static int g_own_interpreter;        /* 1 if this copy started Python */
static struct runtime g_request;     /* the record of the instantiation under way
                                        (~70 kB: not on a host thread's stack) */
static char g_message[MSG_LEN];      /* why the start failed */
static __thread int t_thread_state;  /* this host thread has a Python thread state */

static inline int ready(void) {
    return atomic_load_explicit(&g_state, memory_order_acquire) == 1;
}

/* A message into why (truncated to size: a message, not data). */
static void note(char *why, size_t size, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vsnprintf(why, size, format, args);
    va_end(args);
}

/* The folder of this binary (binaries/linux64). */
static int own_folder(char *out, size_t size) {
    Dl_info info;
    if (!dladdr((void *)&own_folder, &info) || info.dli_fname == NULL) return 0;
    snprintf(out, size, "%s", info.dli_fname);
    char *slash = strrchr(out, '/');
    if (slash == NULL) return 0;
    *slash = '\0';
    return 1;
}

/* The process lock: the first copy's libmsds_fmi2_process.so in the global scope. */
static void find_process_lock(void) {
    void *found = dlsym(RTLD_DEFAULT, PROCESS_LOCK_SYMBOL);
    char folder[PATH_LEN], path[PATH_LEN];
    if (found == NULL && own_folder(folder, sizeof folder) &&
        path_join(path, sizeof path, folder, PROCESS_LOCK_BINARY) &&
        dlopen(path, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE) != NULL)
        found = dlsym(RTLD_DEFAULT, PROCESS_LOCK_SYMBOL);
    g_process_lock = found != NULL ? (pthread_mutex_t *)found : &g_own_lock;
}

static pthread_mutex_t *process_lock(void) {
    pthread_once(&g_process_lock_once, find_process_lock);
    return g_process_lock;
}

/* A file URI (file:///a/b, file://localhost/a/b, file:/a/b, percent-encoded) -> path;
 * 0 if it is none. */
static int uri_to_path(const char *uri, char *out, size_t size) {
    const char *p;
    if (strncmp(uri, "file://", 7) == 0) {
        p = strchr(uri + 7, '/'); /* file://host/path */
        if (p == NULL) return 0;
    } else if (strncmp(uri, "file:/", 6) == 0) {
        p = uri + 5;
    } else {
        return 0;
    }
    size_t n = 0;
    while (*p && n + 1 < size) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], '\0'};
            out[n++] = (char)strtol(hex, NULL, 16);
            p += 3;
        } else {
            out[n++] = *p++;
        }
    }
    while (n > 1 && out[n - 1] == '/') n--;
    out[n] = '\0';
    return *p == '\0';
}

/* Empty pythonfmu's interpreter state (its static std::shared_ptr<PyState>) at process
 * exit, in every host, before pythonfmu's own exit code runs.
 *
 * pythonfmu 0.7 destroys that shared_ptr among its C++ static destructors (registered with
 * __cxa_atexit when its binary is loaded, run by exit()), then runs its
 * __attribute__((destructor)) onLibraryUnload (from _dl_fini, always after them), which
 * assigns nullptr to the destroyed shared_ptr: the use count of its control block (128
 * bytes, freed with the PyState) is decremented in freed memory. When that chunk sits in
 * a malloc bin, this is its bk pointer, and a later free (another library's destructor)
 * aborts the host with "corrupted double-linked list". This handler is registered after
 * pythonfmu's binary is loaded (start_locked), so it runs before those destructors (exit
 * handlers run in reverse order): the shared_ptr is then empty, its destructor and the
 * late assignment touch no memory.
 *
 * Also when the interpreter is finalised (a Python host runs Py_FinalizeEx before exit's
 * handlers): the PyState's destructor only joins its thread, which touches Python only if
 * pythonfmu started the interpreter, and here Python is running before pythonfmu's first
 * fmi2Instantiate. */
static void release_at_exit(void) {
    if (inner.finalize != NULL) inner.finalize();
}

/* Load pythonfmu's binary from this binary's folder. */
static int load_inner(char *why, size_t size) {
    char folder[PATH_LEN], path[PATH_LEN];
    if (!own_folder(folder, sizeof folder) || !path_join(path, sizeof path, folder,
                                                          INNER_BINARY)) {
        note(why, size, "cannot find the folder of this binary");
        return 0;
    }
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        note(why, size, "cannot load pythonfmu's binary %s (%s)", path, dlerror());
        return 0;
    }
    static const struct {
        const char *name;
        void **slot;
    } SYMBOLS[] = {
#define ENTRY(name) {"fmi2" #name, (void **)&inner.name},
        FMI2_FUNCTIONS(ENTRY)
#undef ENTRY
        {"finalizePythonInterpreter", (void **)&inner.finalize},
    };
    for (size_t k = 0; k < sizeof SYMBOLS / sizeof SYMBOLS[0]; k++) {
        *SYMBOLS[k].slot = dlsym(lib, SYMBOLS[k].name);
        if (*SYMBOLS[k].slot == NULL) {
            note(why, size, "%s has no symbol %s", path, SYMBOLS[k].name);
            return 0;
        }
    }
    return 1;
}

/* Start Python and load pythonfmu's binary, once per copy; with the process lock held.
 * rt: the record read for this request (relocated here). 1 on success, else g_message says
 * why (and every later call fails the same way). */
static int start_locked(struct runtime *rt, const char *resources) {
    int state = atomic_load_explicit(&g_state, memory_order_relaxed);
    if (state != 0) return state == 1;
    int ok = runtime_relocate(rt, g_message, sizeof g_message) &&
             python_start(rt, resources, &g_own_interpreter, g_message, sizeof g_message) &&
             load_inner(g_message, sizeof g_message);
    if (g_own_interpreter) t_thread_state = 1; /* python_start kept the main thread state */
    if (ok) atexit(release_at_exit);
    atomic_store_explicit(&g_state, ok ? 1 : -1, memory_order_release);
    return ok;
}

/* One Python thread state per host thread, kept: pythonfmu's PyGILState_Ensure/Release
 * then only take and give the GIL instead of creating and destroying a thread state. */
static inline void thread_state(void) {
    if (t_thread_state) return;
    if (py.ThisThreadState() == NULL) {
        py.GILEnsure();
        py.SaveThread();
    }
    t_thread_state = 1;
}

/* pythonfmu returns fmi2Fatal for any Python exception; the slave says whether the error
 * was its own instance's (fmi2Error) through msds_fmu_bootstrap.take_error_status(). */
static fmi2Status status_of(fmi2Status status) {
    if (status != fmi2Fatal) return status;
    PyGILState_STATE gil = py.GILEnsure();
    PyObject *module = py.ImportModule("msds_fmu_bootstrap");
    PyObject *take = module ? py.GetAttrString(module, "take_error_status") : NULL;
    PyObject *result = take ? py.CallObject(take, NULL) : NULL;
    long reported = result ? py.AsLong(result) : -1;
    if (result == NULL) py.Clear();
    PyObject *refs[] = {result, take, module};
    for (size_t k = 0; k < 3; k++)
        if (refs[k]) py.DecRef(refs[k]);
    py.GILRelease(gil);
    return reported == fmi2Error ? fmi2Error : fmi2Fatal;
}

/* ------------------------------------------------------------------------------------ */
/* Direct values                                                                        */

enum { NOT_REAL = 0, REAL_READABLE = 1, REAL_INPUT = 2 };

typedef struct Direct {
    fmi2Component component;
    double *values;              /* the unit's value array, by value reference */
    const unsigned char *kinds;  /* per value reference: NOT_REAL, REAL_READABLE, REAL_INPUT */
    size_t n;
    struct Direct *next;
} Direct;

static pthread_mutex_t g_direct_lock = PTHREAD_MUTEX_INITIALIZER;
static Direct *g_direct;  /* guarded by g_direct_lock, nodes included */
static __thread double *t_pending_values;
static __thread const unsigned char *t_pending_kinds;
static __thread size_t t_pending_n;

/* Called by the slave's constructor (ctypes), inside fmi2Instantiate: the array and the
 * kinds must live as long as the instance (the slave keeps them). */
__attribute__((visibility("default"))) void msds_register_values(double *values,
                                                                const unsigned char *kinds,
                                                                size_t n) {
    t_pending_values = values;
    t_pending_kinds = kinds;
    t_pending_n = n;
}

/* The node of c; with g_direct_lock held. */
static const Direct *direct_of(fmi2Component c) {
    for (const Direct *d = g_direct; d != NULL; d = d->next)
        if (d->component == c) return d;
    return NULL;
}

/* Copy the values of vr into v if c has direct values and all vr are readable Reals. */
static int direct_get(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    pthread_mutex_lock(&g_direct_lock);
    const Direct *d = direct_of(c);
    size_t k = 0;
    if (d != NULL)
        while (k < n && vr[k] < d->n && d->kinds[vr[k]] != NOT_REAL) k++;
    int done = d != NULL && k == n;
    if (done)
        for (k = 0; k < n; k++) v[k] = d->values[vr[k]];
    pthread_mutex_unlock(&g_direct_lock);
    return done;
}

/* Write v into the inputs vr if c has direct values, all vr are Real inputs, v finite. */
static int direct_set(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                      const fmi2Real v[]) {
    pthread_mutex_lock(&g_direct_lock);
    const Direct *d = direct_of(c);
    size_t k = 0;
    if (d != NULL)
        while (k < n && vr[k] < d->n && d->kinds[vr[k]] == REAL_INPUT && isfinite(v[k])) k++;
    int done = d != NULL && k == n;
    if (done)
        for (k = 0; k < n; k++) d->values[vr[k]] = v[k];
    pthread_mutex_unlock(&g_direct_lock);
    return done;
}

static void direct_add(fmi2Component c) {
    if (c != NULL && t_pending_values != NULL) {
        Direct *d = malloc(sizeof *d);
        if (d != NULL) {
            *d = (Direct){c, t_pending_values, t_pending_kinds, t_pending_n, NULL};
            pthread_mutex_lock(&g_direct_lock);
            d->next = g_direct;
            g_direct = d;
            pthread_mutex_unlock(&g_direct_lock);
        }
    }
    t_pending_values = NULL;
}

static void direct_remove(fmi2Component c) {
    pthread_mutex_lock(&g_direct_lock);
    for (Direct **p = &g_direct; *p != NULL; p = &(*p)->next) {
        if ((*p)->component == c) {
            Direct *gone = *p;
            *p = gone->next;
            free(gone);
            break;
        }
    }
    pthread_mutex_unlock(&g_direct_lock);
}

/* ------------------------------------------------------------------------------------ */
/* The FMI 2.0 functions                                                                */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

/* One line on stderr and to the logger (if any) for an instantiation that returns NULL. */
static void refuse(fmi2String name, const fmi2CallbackFunctions *functions, const char *what,
                   const char *why) {
    fprintf(stderr, "FMU instance '%s': %s: %s\n", name, what, why);
    fflush(stderr);
    if (functions != NULL && functions->logger != NULL)
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "%s: %s", what, why);
}

/* The arguments of fmi2Instantiate checked, the record read: 0 and why if refused. */
static int check_request(fmi2Type fmuType, fmi2String guid, fmi2String resourceLocation,
                         char *resources, struct runtime *rt, char *why, size_t size) {
    if (fmuType != fmi2CoSimulation) {
        note(why, size, "fmuType %d (%s) requested: this FMU is co-simulation only "
                 "(fmi2CoSimulation = 1)", (int)fmuType,
                 fmuType == fmi2ModelExchange ? "fmi2ModelExchange" : "unknown");
        return 0;
    }
    if (resourceLocation == NULL || resourceLocation[0] == '\0') {
        note(why, size, "fmuResourceLocation is %s: expected the file URI of the FMU's "
                 "resources folder (file:///.../resources)",
                 resourceLocation == NULL ? "NULL" : "empty");
        return 0;
    }
    if (!uri_to_path(resourceLocation, resources, PATH_LEN)) {
        note(why, size, "fmuResourceLocation '%.1000s' is not a file URI: expected "
                 "file:///.../resources", resourceLocation);
        return 0;
    }
    if (!runtime_read(resources, rt, why, size)) return 0;
    if (guid == NULL || strcmp(guid, rt->guid) != 0) {
        note(why, size, "GUID '%.200s' is not this FMU's ('%s', from its "
                 "modelDescription.xml)", guid ? guid : "(NULL)", rt->guid);
        return 0;
    }
    return 1;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                              fmi2String resourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    const char *name = instanceName ? instanceName : "?";
    char resources[PATH_LEN], why[MSG_LEN];
    pthread_mutex_t *lock = process_lock();
    pthread_mutex_lock(lock);
    if (!check_request(fmuType, guid, resourceLocation, resources, &g_request, why,
                       sizeof why)) {
        pthread_mutex_unlock(lock);
        refuse(name, functions, "refused", why);
        return NULL;
    }
    if (!start_locked(&g_request, resources)) {
        pthread_mutex_unlock(lock);
        refuse(name, functions, "cannot start", g_message);
        return NULL;
    }
    thread_state();
    t_pending_values = NULL;
    fmi2Component component = inner.Instantiate(instanceName, fmuType, guid, resourceLocation,
                                                functions, visible, loggingOn);
    pthread_mutex_unlock(lock);
    direct_add(component);
    if (component == NULL) {
        fprintf(stderr, "FMU instance '%s': pythonfmu could not instantiate the slave%s\n",
                name, loggingOn ? "" : " (instantiate with logging on for its message)");
        fflush(stderr);
    }
    return component;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!ready() || c == NULL) return;
    thread_state();
    direct_remove(c);
    inner.FreeInstance(c);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    if (!ready()) return fmi2Error;
    if (direct_get(c, vr, n, v)) return fmi2OK;
    thread_state();
    return status_of(inner.GetReal(c, vr, n, v));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    if (!ready()) return fmi2Error;
    if (direct_set(c, vr, n, v)) return fmi2OK;
    thread_state();
    return status_of(inner.SetReal(c, vr, n, v));
}

/* Forward a function returning fmi2Status. */
#define FORWARD(name, params, args)                                                           \
    fmi2Status fmi2##name params {                                                            \
        if (!ready()) return fmi2Error;                                                       \
        thread_state();                                                                       \
        return status_of(inner.name args);                                                    \
    }

FORWARD(SetDebugLogging,
        (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]),
        (c, on, n, categories))
FORWARD(SetupExperiment,
        (fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol, fmi2Real start,
         fmi2Boolean stopDefined, fmi2Real stop),
        (c, tolDefined, tol, start, stopDefined, stop))
FORWARD(EnterInitializationMode, (fmi2Component c), (c))
FORWARD(ExitInitializationMode, (fmi2Component c), (c))
FORWARD(Terminate, (fmi2Component c), (c))
FORWARD(Reset, (fmi2Component c), (c))
FORWARD(GetInteger,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]),
        (c, vr, n, v))
FORWARD(GetBoolean,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]),
        (c, vr, n, v))
FORWARD(GetString,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]),
        (c, vr, n, v))
FORWARD(SetInteger,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]),
        (c, vr, n, v))
FORWARD(SetBoolean,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]),
        (c, vr, n, v))
FORWARD(SetString,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]),
        (c, vr, n, v))
FORWARD(GetFMUstate, (fmi2Component c, fmi2FMUstate *state), (c, state))
FORWARD(SetFMUstate, (fmi2Component c, fmi2FMUstate state), (c, state))
FORWARD(FreeFMUstate, (fmi2Component c, fmi2FMUstate *state), (c, state))
FORWARD(SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate state, size_t *size),
        (c, state, size))
FORWARD(SerializeFMUstate, (fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t n),
        (c, state, bytes, n))
FORWARD(DeSerializeFMUstate,
        (fmi2Component c, const fmi2Byte bytes[], size_t n, fmi2FMUstate *state),
        (c, bytes, n, state))
FORWARD(GetDirectionalDerivative,
        (fmi2Component c, const fmi2ValueReference unknowns[], size_t nu,
         const fmi2ValueReference knowns[], size_t nk, const fmi2Real dv_known[],
         fmi2Real dv_unknown[]),
        (c, unknowns, nu, knowns, nk, dv_known, dv_unknown))
FORWARD(SetRealInputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer order[],
         const fmi2Real value[]),
        (c, vr, n, order, value))
FORWARD(GetRealOutputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer order[],
         fmi2Real value[]),
        (c, vr, n, order, value))
FORWARD(DoStep,
        (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint),
        (c, t, h, noSetFMUStatePriorToCurrentPoint))
FORWARD(CancelStep, (fmi2Component c), (c))
FORWARD(GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *value), (c, s, value))
FORWARD(GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *value),
        (c, s, value))
FORWARD(GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *value),
        (c, s, value))
FORWARD(GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value),
        (c, s, value))
FORWARD(GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *value),
        (c, s, value))
