/*
 * The Python a Python FMU runs in (see python_runtime.h and msds_fmi2_shim.c's header).
 *
 * Which Python, in order:
 *   1. the process's own, if it holds one in its global symbol scope (a Python host, or a C
 *      host linked against libpython), started or not: used if it is the FMU's Python
 *      version (major.minor), else refused in one line: a second libpython beside the
 *      first would crash the host. If the host has not started it, it is started here,
 *      isolated, with the home of its own installation;
 *   2. else the one MSDS_FMU_PYTHON names (a Python installation's folder, sys.base_prefix,
 *      or its shared library libpythonX.Y.so.1.0);
 *   3. else the recorded one (the Python that built the FMU).
 * The package folders (numpy) are those of MSDS_FMU_PACKAGES (folders separated by ':'),
 * else the recorded ones. An interpreter started here is isolated: PYTHONHOME, PYTHONPATH,
 * the user's site folder and the host's PATH are ignored.
 */
#define _GNU_SOURCE
#include "python_runtime.h"

#include <dlfcn.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

struct python_api py;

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
    {"PyDict_GetItemString", (void **)&py.DictGetItemString},
    {"PyDict_DelItemString", (void **)&py.DictDelItemString},
};
#define N_PY_SYMBOLS (sizeof PY_SYMBOLS / sizeof PY_SYMBOLS[0])

static int say(char *why, size_t size, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vsnprintf(why, size, format, args);
    va_end(args);
    return 0;
}

int path_join(char *out, size_t size, const char *a, const char *b) {
    int n = snprintf(out, size, "%s/%s", a, b);
    return n >= 0 && (size_t)n < size;
}

static int is_folder(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

int runtime_read(const char *resources, struct runtime *rt, char *why, size_t size) {
    char path[PATH_LEN];
    if (!path_join(path, sizeof path, resources, RUNTIME_FILE))
        return say(why, size, "resource folder path too long: %.200s...", resources);
    FILE *file = fopen(path, "r");
    if (file == NULL) return say(why, size, "cannot read %s (%s)", path, strerror(errno));
    memset(rt, 0, sizeof *rt);
    rt->python_from = rt->sites_from = "recorded";
    char line[PATH_LEN + 64];
    while (fgets(line, sizeof line, file)) {
        line[strcspn(line, "\r\n")] = '\0';
        char *value = strchr(line, '=');
        if (line[0] == '#' || value == NULL) continue;
        *value++ = '\0';
        if (strcmp(line, "guid") == 0) {
            snprintf(rt->guid, sizeof rt->guid, "%s", value);
        } else if (strcmp(line, "python_version") == 0) {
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
    if (rt->guid[0] == '\0' || rt->version[0] == '\0' || rt->home[0] == '\0')
        return say(why, size, "%s: guid, python_version or home missing", path);
    return 1;
}

/* The installation folder of a Python library: the nearest folder above it holding
 * lib/pythonX.Y/os.py (/usr for /usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0). */
static int home_of_library(const char *library, const char *version, char *home,
                           size_t size) {
    char folder[PATH_LEN], landmark[PATH_LEN + 64];
    if (realpath(library, folder) == NULL) return 0;
    for (int level = 0; level < 4; level++) {
        char *slash = strrchr(folder, '/');
        if (slash == NULL || slash == folder) return 0;
        *slash = '\0';
        snprintf(landmark, sizeof landmark, "%s/lib/python%s/os.py", folder, version);
        if (access(landmark, F_OK) == 0) {
            snprintf(home, size, "%s", folder);
            return 1;
        }
    }
    return 0;
}

/* The shared library of the Python installed in home (lib/ or lib/<multiarch>/). */
static int library_of_home(const char *home, const char *version, char *library,
                           size_t size) {
    static const char *const FOLDERS[] = {"lib", "lib/x86_64-linux-gnu", "lib64"};
    for (size_t k = 0; k < sizeof FOLDERS / sizeof FOLDERS[0]; k++) {
        snprintf(library, size, "%s/%s/libpython%s.so.1.0", home, FOLDERS[k], version);
        if (access(library, F_OK) == 0) return 1;
    }
    return 0;
}

int runtime_relocate(struct runtime *rt, char *why, size_t size) {
    const char *python = getenv(ENV_PYTHON);
    if (python != NULL && python[0] != '\0') {
        struct stat st;
        if (stat(python, &st) != 0)
            return say(why, size, "%s=%s: %s (expected a Python %s installation's folder, "
                       "its sys.base_prefix, or its libpython%s.so.1.0)", ENV_PYTHON, python,
                       strerror(errno), rt->version, rt->version);
        if (S_ISDIR(st.st_mode)) {
            snprintf(rt->home, sizeof rt->home, "%s", python);
            if (!library_of_home(python, rt->version, rt->libpython, sizeof rt->libpython))
                return say(why, size, "%s=%s: no lib/libpython%s.so.1.0 in it (expected a "
                           "Python %s installation with its shared library)", ENV_PYTHON,
                           python, rt->version, rt->version);
        } else {
            snprintf(rt->libpython, sizeof rt->libpython, "%s", python);
            if (!home_of_library(python, rt->version, rt->home, sizeof rt->home))
                return say(why, size, "%s=%s: no lib/python%s/os.py above it (expected the "
                           "shared library of a Python %s installation)", ENV_PYTHON, python,
                           rt->version, rt->version);
        }
        rt->python_from = ENV_PYTHON;
    }
    const char *packages = getenv(ENV_PACKAGES);
    if (packages != NULL && packages[0] != '\0') {
        char list[MAX_SITES * 256];
        snprintf(list, sizeof list, "%s", packages);
        rt->n_sites = 0;
        for (char *save = NULL, *folder = strtok_r(list, ":", &save); folder != NULL;
             folder = strtok_r(NULL, ":", &save)) {
            if (!is_folder(folder))
                return say(why, size, "%s: %s is not a folder (expected package folders "
                           "holding numpy, e.g. a site-packages, separated by ':')",
                           ENV_PACKAGES, folder);
            if (rt->n_sites == MAX_SITES)
                return say(why, size, "%s: more than %d folders", ENV_PACKAGES, MAX_SITES);
            snprintf(rt->sites[rt->n_sites++], PATH_LEN, "%s", folder);
        }
        rt->sites_from = ENV_PACKAGES;
    }
    return 1;
}

static int resolve(void *handle, const char *from, char *why, size_t size) {
    for (size_t k = 0; k < N_PY_SYMBOLS; k++) {
        *PY_SYMBOLS[k].slot = dlsym(handle, PY_SYMBOLS[k].name);
        if (*PY_SYMBOLS[k].slot == NULL)
            return say(why, size, "%s has no symbol %s", from, PY_SYMBOLS[k].name);
    }
    return 1;
}

/* Whether Py_GetVersion() ("3.11.7 (main, ...") is of major.minor version. */
static int same_version(const char *full, const char *version) {
    size_t n = strlen(version);
    return strncmp(full, version, n) == 0 && (full[n] == '.' || full[n] == ' ');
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

/* Start the loaded, resolved libpython, isolated, with home (none: its own default). */
static int initialise(const char *home, const char *version, char *why, size_t size) {
    PyConfig config;
    py.ConfigInitIsolated(&config);     /* no PYTHONHOME/PYTHONPATH, no user site, no PATH */
    config.site_import = 0;             /* sys.path gets the package folders only */
    config.install_signal_handlers = 0; /* the host owns the signals */
    PyStatus status = {0};
    if (home[0] != '\0') status = py.ConfigSetBytesString(&config, &config.home, home);
    if (!py.StatusException(status)) status = py.InitializeFromConfig(&config);
    py.ConfigClear(&config);
    if (py.StatusException(status))
        return say(why, size, "cannot start Python %s with home %s: %s", version,
                   home[0] ? home : "(its own)", status.err_msg ? status.err_msg : "?");
    return 1; /* this thread holds the GIL and the main thread state */
}

/* How python_start got the GIL: by starting the interpreter (own), or from the host's. */
struct started {
    int own;
    PyGILState_STATE gil;  /* of PyGILState_Ensure, if not own */
    char home[PATH_LEN];   /* of the interpreter started, if own ("": its default) */
};

/* The process holds a libpython (its Py_IsInitialized is host): use it if it is the FMU's
 * Python version, starting it if the host has not. */
static int join_process_python(void *host, const struct runtime *rt, struct started *s,
                               char *why, size_t size) {
    Dl_info info;
    const char *file = dladdr(host, &info) && info.dli_fname ? info.dli_fname : "?";
    const char *(*version_of)(void) = (const char *(*)(void))dlsym(RTLD_DEFAULT,
                                                                   "Py_GetVersion");
    const char *full = version_of != NULL ? version_of() : "?";
    int started = ((int (*)(void))host)();
    if (!same_version(full, rt->version))
        return say(why, size, "this process holds Python %.*s (%s, %s): this FMU needs Python "
                   "%s (its packages are built for it), and a second Python library beside "
                   "the first would crash the host; run it in a process without Python or "
                   "with Python %s", (int)strcspn(full, " "), full, file,
                   started ? "started" : "not started", rt->version, rt->version);
    if (!resolve(RTLD_DEFAULT, file, why, size)) return 0;
    if (started) {
        s->gil = py.GILEnsure();
        return 1;
    }
    char real_file[PATH_LEN], real_recorded[PATH_LEN];
    if (rt->libpython[0] && realpath(file, real_file) && realpath(rt->libpython, real_recorded)
        && strcmp(real_file, real_recorded) == 0)
        snprintf(s->home, sizeof s->home, "%s", rt->home);
    else
        home_of_library(file, rt->version, s->home, sizeof s->home);
    s->own = 1;
    return initialise(s->home, rt->version, why, size);
}

/* Load the recorded or relocated libpython and start it. */
static int load_python(const struct runtime *rt, struct started *s, char *why, size_t size) {
    if (rt->libpython[0] == '\0')
        return say(why, size, "no Python in this process, and the FMU was built with a Python "
                   "that has no shared library: set %s to a Python %s installation",
                   ENV_PYTHON, rt->version);
    if (access(rt->libpython, R_OK) != 0) {
        int error = errno;
        return say(why, size, "cannot read %s (%s; %s Python, user id %u): set %s to a Python "
                   "%s you can read (its sys.base_prefix) and %s to its package folders with "
                   "numpy", rt->libpython, strerror(error), rt->python_from,
                   (unsigned)getuid(), ENV_PYTHON, rt->version, ENV_PACKAGES);
    }
    const char *base = strrchr(rt->libpython, '/');
    char expected[64];
    snprintf(expected, sizeof expected, "libpython%s.", rt->version);
    if (strncmp(base ? base + 1 : rt->libpython, expected, strlen(expected)) != 0)
        return say(why, size, "%s is not the library of a Python %s (%s Python)",
                   rt->libpython, rt->version, rt->python_from);
    void *lib = dlopen(rt->libpython, RTLD_NOW | RTLD_GLOBAL);
    if (lib == NULL) return say(why, size, "cannot load %s (%s)", rt->libpython, dlerror());
    if (!resolve(lib, rt->libpython, why, size)) return 0;
    if (!same_version(py.GetVersion(), rt->version))
        return say(why, size, "%s is Python %.*s, this FMU needs Python %s", rt->libpython,
                   (int)strcspn(py.GetVersion(), " "), py.GetVersion(), rt->version);
    if (py.IsInitialized()) { /* started meanwhile by another library of the process */
        s->gil = py.GILEnsure();
        return 1;
    }
    if (access(rt->home, R_OK | X_OK) != 0)
        return say(why, size, "cannot read the Python home %s (%s; %s Python): set %s to a "
                   "Python %s you can read", rt->home, strerror(errno), rt->python_from,
                   ENV_PYTHON, rt->version);
    s->own = 1;
    snprintf(s->home, sizeof s->home, "%s", rt->home);
    return initialise(rt->home, rt->version, why, size);
}

/* sys.path: the package folders appended (site.addsitedir, which also runs their .pth
 * files) where missing, and the FMU's resources first. With the GIL held. */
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

/* The slave module of the same name another FMU imported into this process (its file not
 * in this FMU's resources folder) is dropped from sys.modules, so that this FMU's own
 * script runs, and with it its package check (fmus/fmu_bootstrap.py,
 * check_loaded_modules): an FMU never runs another FMU's script. With the GIL held. */
static void forget_foreign_slave(const char *module, const char *resources) {
    PyObject *modules = py.SysGetObject("modules"); /* borrowed */
    PyObject *loaded = modules ? py.DictGetItemString(modules, module) : NULL; /* borrowed */
    if (loaded == NULL) return;
    PyObject *file = py.GetAttrString(loaded, "__file__");
    const char *text = file ? py.AsUTF8(file) : NULL;
    char folder[PATH_LEN] = "", own[PATH_LEN], real_folder[PATH_LEN];
    int same = 0;
    if (text != NULL && strlen(text) < sizeof folder) {
        strcpy(folder, text);
        char *slash = strrchr(folder, '/');
        if (slash != NULL) *slash = '\0';
        same = realpath(folder, real_folder) != NULL && realpath(resources, own) != NULL &&
               strcmp(real_folder, own) == 0;
    }
    if (file) py.DecRef(file);
    py.Clear(); /* a module without __file__: no error left behind */
    if (!same && py.DictDelItemString(modules, module) != 0) py.Clear();
}

/* Import the FMU's slave module (named in resources/slavemodule.txt). With the GIL held. */
static int import_slave(const char *resources, char *why, size_t size) {
    char path[PATH_LEN], module[256] = "";
    if (!path_join(path, sizeof path, resources, "slavemodule.txt"))
        return say(why, size, "resource folder path too long");
    FILE *file = fopen(path, "r");
    if (file == NULL || fgets(module, sizeof module, file) == NULL) {
        if (file) fclose(file);
        return say(why, size, "cannot read %s", path);
    }
    fclose(file);
    module[strcspn(module, "\r\n ")] = '\0';
    forget_foreign_slave(module, resources);
    PyObject *imported = py.ImportModule(module);
    if (imported == NULL) {
        exception_text(why, size);
        return 0;
    }
    py.DecRef(imported);
    return 1;
}

int python_start(const struct runtime *rt, const char *resources, int *own, char *why,
                 size_t size) {
    struct started s = {0, PyGILState_LOCKED, ""};
    void *host = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    int ok = host != NULL ? join_process_python(host, rt, &s, why, size)
                          : load_python(rt, &s, why, size);
    *own = s.own;
    if (!ok) return 0;
    /* the GIL is held by this thread */
    char detail[MSG_LEN];
    ok = prepare_path(rt, resources, detail, sizeof detail) &&
         import_slave(resources, detail, sizeof detail);
    if (!ok) {
        char sites[MSG_LEN] = "";
        for (int k = 0; k < rt->n_sites; k++) {
            size_t used = strlen(sites);
            snprintf(sites + used, sizeof sites - used, "%s%s", k ? ", " : "", rt->sites[k]);
        }
        say(why, size, "%s (Python %s, home %s, packages searched in (%s): %s; %s names "
            "others)", detail, rt->version,
            !s.own ? "of the host" : s.home[0] ? s.home : "its own", rt->sites_from,
            sites[0] ? sites : "-", ENV_PACKAGES);
    }
    if (s.own)
        py.SaveThread(); /* keep the main thread state, release the GIL */
    else
        py.GILRelease(s.gil);
    return ok;
}
