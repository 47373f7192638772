/*
 * The binary of every Python FMU of this project (binaries/linux64/<modelIdentifier>.so).
 *
 * pythonfmu's prebuilt binary (shipped beside this one as libpythonfmu-export.so) runs the
 * unit's Python code, but it expects a Python interpreter already in the process: it is
 * not linked against libpython, and it starts the interpreter with whatever home the
 * host's PATH suggests. This shim makes the FMU load in any FMI host:
 *
 *   1. On the first fmi2Instantiate it reads resources/msds_python_runtime.txt, written by
 *      `msds build`: the Python version, libpython, the Python home and the folders that
 *      provide numpy, scipy and numba.
 *   2. In a host with no Python (a C/C++ tool) it loads that libpython with RTLD_GLOBAL
 *      and starts an isolated interpreter (environment variables and the host's PATH are
 *      ignored) with that home. In a Python host it uses the host's interpreter, if it is
 *      the same Python version. Either way the recorded package folders are appended to
 *      sys.path (site.addsitedir) when they are not there yet.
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
 * It keeps one Python thread state per host thread (pythonfmu would create and destroy
 * one in every call), returns fmi2Error instead of pythonfmu's fmi2Fatal when the unit
 * reported an error of its own instance (fmus/slave.py), and at process exit releases
 * pythonfmu's interpreter state before the C++ runtime is torn down. Python symbols are
 * resolved with dlsym only, so the shim itself loads without Python; Python.h is used
 * for the types.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MSG_LEN 4096
#define PATH_LEN 4096
#define MAX_SITES 16
#define RUNTIME_FILE "msds_python_runtime.txt"
#define INNER_BINARY "libpythonfmu-export.so"

/* ------------------------------------------------------------------------------------ */
/* Python C API, resolved at run time                                                   */

static struct {
    int (*IsInitialized)(void);
    const char *(*GetVersion)(void);
    void (*ConfigInitIsolated)(PyConfig *);
    PyStatus (*ConfigSetBytesString)(PyConfig *, wchar_t **, const char *);
    void (*ConfigClear)(PyConfig *);
    PyStatus (*InitializeFromConfig)(const PyConfig *);
    int (*StatusException)(PyStatus);
    PyThreadState *(*SaveThread)(void);
    PyGILState_STATE (*GILEnsure)(void);
    void (*GILRelease)(PyGILState_STATE);
    PyThreadState *(*ThisThreadState)(void);
    PyObject *(*ImportModule)(const char *);
    PyObject *(*GetAttrString)(PyObject *, const char *);
    PyObject *(*CallObject)(PyObject *, PyObject *);
    PyObject *(*CallArgs)(PyObject *, ...);
    PyObject *(*DecodeFS)(const char *);
    PyObject *(*SysGetObject)(const char *);
    int (*ListInsert)(PyObject *, Py_ssize_t, PyObject *);
    int (*Contains)(PyObject *, PyObject *);
    PyObject *(*Str)(PyObject *);
    const char *(*AsUTF8)(PyObject *);
    long (*AsLong)(PyObject *);
    void (*Fetch)(PyObject **, PyObject **, PyObject **);
    void (*Clear)(void);
    void (*DecRef)(PyObject *);
} py;

struct symbol {
    const char *name;
    void **slot;
};

static const struct symbol PY_SYMBOLS[] = {
    {"Py_IsInitialized", (void **)&py.IsInitialized},
    {"Py_GetVersion", (void **)&py.GetVersion},
    {"PyConfig_InitIsolatedConfig", (void **)&py.ConfigInitIsolated},
    {"PyConfig_SetBytesString", (void **)&py.ConfigSetBytesString},
    {"PyConfig_Clear", (void **)&py.ConfigClear},
    {"Py_InitializeFromConfig", (void **)&py.InitializeFromConfig},
    {"PyStatus_Exception", (void **)&py.StatusException},
    {"PyEval_SaveThread", (void **)&py.SaveThread},
    {"PyGILState_Ensure", (void **)&py.GILEnsure},
    {"PyGILState_Release", (void **)&py.GILRelease},
    {"PyGILState_GetThisThreadState", (void **)&py.ThisThreadState},
    {"PyImport_ImportModule", (void **)&py.ImportModule},
    {"PyObject_GetAttrString", (void **)&py.GetAttrString},
    {"PyObject_CallObject", (void **)&py.CallObject},
    {"PyObject_CallFunctionObjArgs", (void **)&py.CallArgs},
    {"PyUnicode_DecodeFSDefault", (void **)&py.DecodeFS},
    {"PySys_GetObject", (void **)&py.SysGetObject},
    {"PyList_Insert", (void **)&py.ListInsert},
    {"PySequence_Contains", (void **)&py.Contains},
    {"PyObject_Str", (void **)&py.Str},
    {"PyUnicode_AsUTF8", (void **)&py.AsUTF8},
    {"PyLong_AsLong", (void **)&py.AsLong},
    {"PyErr_Fetch", (void **)&py.Fetch},
    {"PyErr_Clear", (void **)&py.Clear},
    {"Py_DecRef", (void **)&py.DecRef},
};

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
/* State of this binary (one per FMU file loaded)                                      */

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static int g_state;                  /* 0 = not started, 1 = ready, -1 = failed */
static int g_own_interpreter;        /* 1 if this shim started Python (no Python host) */
static char g_message[MSG_LEN];      /* why the start failed */
static __thread int t_thread_state;  /* this host thread has a Python thread state */

struct runtime {
    char version[32];                /* "3.11" */
    char libpython[PATH_LEN];
    char home[PATH_LEN];
    char sites[MAX_SITES][PATH_LEN];
    int n_sites;
};

static void fail(const char *format, ...) {
    va_list args;
    va_start(args, format);
    vsnprintf(g_message, sizeof g_message, format, args);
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

/* A file URI (file:///a/b, file:/a/b, percent-encoded) or a plain path -> path. */
static void uri_to_path(const char *uri, char *out, size_t size) {
    const char *p = uri;
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (*p != '/') p = strchr(p, '/') ? strchr(p, '/') : p; /* file://host/path */
    } else if (strncmp(p, "file:", 5) == 0) {
        p += 5;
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
}

static int read_runtime(const char *resources, struct runtime *rt) {
    char path[PATH_LEN];
    snprintf(path, sizeof path, "%s/%s", resources, RUNTIME_FILE);
    FILE *file = fopen(path, "r");
    if (file == NULL) {
        fail("cannot read %s", path);
        return 0;
    }
    memset(rt, 0, sizeof *rt);
    char line[PATH_LEN + 64];
    while (fgets(line, sizeof line, file)) {
        line[strcspn(line, "\r\n")] = '\0';
        char *value = strchr(line, '=');
        if (line[0] == '#' || value == NULL) continue;
        *value++ = '\0';
        if (strcmp(line, "python_version") == 0) {
            snprintf(rt->version, sizeof rt->version, "%s", value);
        } else if (strcmp(line, "libpython") == 0) {
            snprintf(rt->libpython, sizeof rt->libpython, "%s", value);
        } else if (strcmp(line, "home") == 0) {
            snprintf(rt->home, sizeof rt->home, "%s", value);
        } else if (strcmp(line, "site") == 0 && rt->n_sites < MAX_SITES) {
            snprintf(rt->sites[rt->n_sites++], PATH_LEN, "%s", value);
        }
    }
    fclose(file);
    if (rt->version[0] == '\0' || rt->home[0] == '\0') {
        fail("%s: python_version or home missing", path);
        return 0;
    }
    return 1;
}

static int resolve(void *handle, const struct symbol *symbols, size_t n, const char *from) {
    for (size_t k = 0; k < n; k++) {
        *symbols[k].slot = dlsym(handle, symbols[k].name);
        if (*symbols[k].slot == NULL) {
            fail("%s has no symbol %s", from, symbols[k].name);
            return 0;
        }
    }
    return 1;
}

/* "Type: message" of the pending Python exception (cleared), into out. */
static void exception_text(char *out, size_t size) {
    PyObject *type = NULL, *value = NULL, *trace = NULL;
    py.Fetch(&type, &value, &trace);
    const char *name = "error";
    PyObject *name_obj = type ? py.GetAttrString(type, "__name__") : NULL;
    if (name_obj) name = py.AsUTF8(name_obj);
    PyObject *text = value ? py.Str(value) : NULL;
    const char *detail = text ? py.AsUTF8(text) : "";
    snprintf(out, size, "%s: %s", name ? name : "error", detail ? detail : "");
    py.Clear();
    PyObject *refs[] = {name_obj, text, type, value, trace};
    for (size_t k = 0; k < sizeof refs / sizeof refs[0]; k++)
        if (refs[k]) py.DecRef(refs[k]);
}

static void sites_text(const struct runtime *rt, char *out, size_t size) {
    out[0] = '\0';
    for (int k = 0; k < rt->n_sites; k++) {
        size_t used = strlen(out);
        snprintf(out + used, size - used, "%s%s", k ? ", " : "", rt->sites[k]);
    }
}

/* Start (or join) the interpreter. Returns with the GIL held by this thread. */
static int start_python(const struct runtime *rt, PyGILState_STATE *gil) {
    void *host = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (host != NULL && ((int (*)(void))host)()) {
        /* a Python host: its interpreter, if it is the same Python */
        if (!resolve(RTLD_DEFAULT, PY_SYMBOLS, sizeof PY_SYMBOLS / sizeof PY_SYMBOLS[0],
                     "the host process"))
            return 0;
        const char *version = py.GetVersion();
        size_t n = strlen(rt->version);
        if (strncmp(version, rt->version, n) != 0 || (version[n] != '.' && version[n] != ' ')) {
            fail("the host's Python is %.*s, this FMU needs Python %s (its packages are built "
                 "for it)", (int)strcspn(version, " "), version, rt->version);
            return 0;
        }
        *gil = py.GILEnsure();
        return 1;
    }
    if (rt->libpython[0] == '\0') {
        fail("no Python in this process, and the FMU was built with a Python that has no "
             "shared library: it runs only in a Python %s host", rt->version);
        return 0;
    }
    void *lib = dlopen(rt->libpython, RTLD_NOW | RTLD_GLOBAL);
    if (lib == NULL) {
        fail("cannot load %s (%s)", rt->libpython, dlerror());
        return 0;
    }
    if (!resolve(lib, PY_SYMBOLS, sizeof PY_SYMBOLS / sizeof PY_SYMBOLS[0], rt->libpython))
        return 0;
    if (py.IsInitialized()) { /* started meanwhile by another FMU's shim */
        *gil = py.GILEnsure();
        return 1;
    }
    PyConfig config;
    py.ConfigInitIsolated(&config);     /* no PYTHONHOME/PYTHONPATH, no user site, no PATH */
    config.site_import = 0;             /* sys.path gets the recorded folders only */
    config.install_signal_handlers = 0; /* the host owns the signals */
    PyStatus status = py.ConfigSetBytesString(&config, &config.home, rt->home);
    if (!py.StatusException(status)) status = py.InitializeFromConfig(&config);
    py.ConfigClear(&config);
    if (py.StatusException(status)) {
        fail("cannot start Python %s with home %s: %s", rt->version, rt->home,
             status.err_msg ? status.err_msg : "?");
        return 0;
    }
    g_own_interpreter = 1;
    *gil = PyGILState_LOCKED; /* this thread holds the GIL and the main thread state */
    return 1;
}

/* sys.path: the recorded package folders appended (site.addsitedir, which also runs their
 * .pth files) where missing, and the FMU's resources first. With the GIL held. */
static int prepare_path(const struct runtime *rt, const char *resources, char *why,
                        size_t size) {
    PyObject *sys_path = py.SysGetObject("path"); /* borrowed */
    PyObject *site = py.ImportModule("site");
    PyObject *addsitedir = site ? py.GetAttrString(site, "addsitedir") : NULL;
    int ok = sys_path != NULL && addsitedir != NULL;
    for (int k = 0; ok && k < rt->n_sites; k++) {
        PyObject *folder = py.DecodeFS(rt->sites[k]);
        ok = folder != NULL;
        if (ok && py.Contains(sys_path, folder) == 0) {
            PyObject *result = py.CallArgs(addsitedir, folder, NULL);
            ok = result != NULL;
            if (result) py.DecRef(result);
        }
        if (folder) py.DecRef(folder);
    }
    if (ok) {
        PyObject *folder = py.DecodeFS(resources);
        ok = folder != NULL;
        if (ok && py.Contains(sys_path, folder) == 0) ok = py.ListInsert(sys_path, 0, folder) == 0;
        if (folder) py.DecRef(folder);
    }
    if (!ok) exception_text(why, size);
    if (addsitedir) py.DecRef(addsitedir);
    if (site) py.DecRef(site);
    return ok;
}

/* Import the FMU's slave module (named in resources/slavemodule.txt). With the GIL held. */
static int import_slave(const char *resources, char *why, size_t size) {
    char path[PATH_LEN], module[256] = "";
    snprintf(path, sizeof path, "%s/slavemodule.txt", resources);
    FILE *file = fopen(path, "r");
    if (file == NULL || fgets(module, sizeof module, file) == NULL) {
        if (file) fclose(file);
        snprintf(why, size, "cannot read %s", path);
        return 0;
    }
    fclose(file);
    module[strcspn(module, "\r\n ")] = '\0';
    PyObject *imported = py.ImportModule(module);
    if (imported == NULL) {
        exception_text(why, size);
        return 0;
    }
    py.DecRef(imported);
    return 1;
}

static void release_at_exit(void) {
    /* pythonfmu's state must go before the C++ runtime destroys its globals */
    if (inner.finalize != NULL && py.IsInitialized != NULL && py.IsInitialized())
        inner.finalize();
}

/* Load Python and pythonfmu's binary once; 1 on success, else g_message says why. */
static int start(const char *resource_uri) {
    pthread_mutex_lock(&g_lock);
    if (g_state != 0) {
        pthread_mutex_unlock(&g_lock);
        return g_state == 1;
    }
    char folder[PATH_LEN], resources[PATH_LEN];
    struct runtime rt;
    int ok = own_folder(folder, sizeof folder);
    if (!ok) fail("cannot find the folder of this binary");
    if (ok) {
        if (resource_uri != NULL && resource_uri[0] != '\0') {
            uri_to_path(resource_uri, resources, sizeof resources);
        } else {
            snprintf(resources, sizeof resources, "%s/../../resources", folder);
        }
        ok = read_runtime(resources, &rt);
    }
    PyGILState_STATE gil = PyGILState_UNLOCKED;
    int have_gil = 0;
    if (ok) ok = have_gil = start_python(&rt, &gil);
    if (ok) {
        char why[MSG_LEN], sites[MSG_LEN];
        ok = prepare_path(&rt, resources, why, sizeof why) &&
             import_slave(resources, why, sizeof why);
        if (!ok) {
            sites_text(&rt, sites, sizeof sites);
            fail("%s (Python %s, home %s, packages searched in: %s)", why, rt.version,
                 g_own_interpreter ? rt.home : "of the host", sites[0] ? sites : "-");
        }
    }
    if (have_gil) {
        if (g_own_interpreter) {
            py.SaveThread(); /* keep the main thread state, release the GIL */
            t_thread_state = 1;
        } else {
            py.GILRelease(gil);
        }
    }
    if (ok) {
        char path[PATH_LEN];
        snprintf(path, sizeof path, "%s/%s", folder, INNER_BINARY);
        void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        if (lib == NULL) {
            fail("cannot load pythonfmu's binary %s (%s)", path, dlerror());
            ok = 0;
        }
        static const struct symbol INNER_SYMBOLS[] = {
#define ENTRY(name) {"fmi2" #name, (void **)&inner.name},
            FMI2_FUNCTIONS(ENTRY)
#undef ENTRY
            {"finalizePythonInterpreter", (void **)&inner.finalize},
        };
        if (ok) ok = resolve(lib, INNER_SYMBOLS, sizeof INNER_SYMBOLS / sizeof INNER_SYMBOLS[0],
                             path);
        if (ok) atexit(release_at_exit);
    }
    g_state = ok ? 1 : -1;
    pthread_mutex_unlock(&g_lock);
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

static Direct *g_direct;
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

static Direct *direct_of(fmi2Component c) {
    for (Direct *d = g_direct; d != NULL; d = d->next)
        if (d->component == c) return d;
    return NULL;
}

static void direct_add(fmi2Component c) {
    if (c != NULL && t_pending_values != NULL) {
        Direct *d = malloc(sizeof *d);
        if (d != NULL) {
            *d = (Direct){c, t_pending_values, t_pending_kinds, t_pending_n, NULL};
            pthread_mutex_lock(&g_lock);
            d->next = g_direct;
            g_direct = d;
            pthread_mutex_unlock(&g_lock);
        }
    }
    t_pending_values = NULL;
}

static void direct_remove(fmi2Component c) {
    pthread_mutex_lock(&g_lock);
    for (Direct **p = &g_direct; *p != NULL; p = &(*p)->next) {
        if ((*p)->component == c) {
            Direct *gone = *p;
            *p = gone->next;
            free(gone);
            break;
        }
    }
    pthread_mutex_unlock(&g_lock);
}

/* ------------------------------------------------------------------------------------ */
/* The FMI 2.0 functions                                                                */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String guid,
                              fmi2String resourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    if (!start(resourceLocation)) {
        const char *name = instanceName ? instanceName : "?";
        fprintf(stderr, "FMU instance '%s': cannot start: %s\n", name, g_message);
        fflush(stderr);
        if (functions != NULL && functions->logger != NULL)
            functions->logger(functions->componentEnvironment, name, fmi2Error,
                              "logStatusError", "cannot start: %s", g_message);
        return NULL;
    }
    thread_state();
    t_pending_values = NULL;
    fmi2Component component = inner.Instantiate(instanceName, fmuType, guid, resourceLocation,
                                                functions, visible, loggingOn);
    direct_add(component);
    if (component == NULL) {
        fprintf(stderr, "FMU instance '%s': pythonfmu could not instantiate the slave%s\n",
                instanceName ? instanceName : "?",
                loggingOn ? "" : " (instantiate with logging on for its message)");
        fflush(stderr);
    }
    return component;
}

void fmi2FreeInstance(fmi2Component c) {
    if (g_state != 1 || c == NULL) return;
    thread_state();
    direct_remove(c);
    inner.FreeInstance(c);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    if (g_state != 1) return fmi2Error;
    const Direct *d = direct_of(c);
    if (d != NULL) {
        size_t k = 0;
        while (k < n && vr[k] < d->n && d->kinds[vr[k]] != NOT_REAL) k++;
        if (k == n) {
            for (k = 0; k < n; k++) v[k] = d->values[vr[k]];
            return fmi2OK;
        }
    }
    thread_state();
    return status_of(inner.GetReal(c, vr, n, v));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[]) {
    if (g_state != 1) return fmi2Error;
    const Direct *d = direct_of(c);
    if (d != NULL) {
        size_t k = 0;
        while (k < n && vr[k] < d->n && d->kinds[vr[k]] == REAL_INPUT && isfinite(v[k])) k++;
        if (k == n) {
            for (k = 0; k < n; k++) d->values[vr[k]] = v[k];
            return fmi2OK;
        }
    }
    thread_state();
    return status_of(inner.SetReal(c, vr, n, v));
}

/* Forward a function returning fmi2Status. */
#define FORWARD(name, params, args)                                                           \
    fmi2Status fmi2##name params {                                                            \
        if (g_state != 1) return fmi2Error;                                                   \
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
