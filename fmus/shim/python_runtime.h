/*
 * The Python a Python FMU of this project runs in: its record, where the user relocates
 * it, and starting or joining it (python_runtime.c). Used by msds_fmi2_shim.c.
 */
#ifndef MSDS_PYTHON_RUNTIME_H
#define MSDS_PYTHON_RUNTIME_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <stddef.h>

#define MSG_LEN 4096
#define PATH_LEN 4096
#define MAX_SITES 16
#define RUNTIME_FILE "msds_python_runtime.txt"
/* The user's relocation of the recorded Python and package folders. */
#define ENV_PYTHON "MSDS_FMU_PYTHON"
#define ENV_PACKAGES "MSDS_FMU_PACKAGES"

/* The record resources/msds_python_runtime.txt (written by msds build), after the user's
 * relocation (runtime_relocate). */
struct runtime {
    char guid[128];                  /* the FMU's GUID (its modelDescription.xml's) */
    char version[32];                /* "3.11" */
    char libpython[PATH_LEN];        /* "" if the building Python had no shared library */
    char home[PATH_LEN];             /* sys.base_prefix of that Python */
    char sites[MAX_SITES][PATH_LEN]; /* package folders (numpy) */
    int n_sites;
    const char *python_from;         /* "recorded" or ENV_PYTHON */
    const char *sites_from;          /* "recorded" or ENV_PACKAGES */
};

/* The Python C API, resolved at run time with dlsym (the shim loads without Python). */
struct python_api {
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
    PyObject *(*DictGetItemString)(PyObject *, const char *);
    int (*DictDelItemString)(PyObject *, const char *);
};

/* Filled by python_start; read only after it succeeded. */
extern struct python_api py;

/* "a/b" into out; 0 (and out truncated) if it does not fit. */
int path_join(char *out, size_t size, const char *a, const char *b);

/* Read resources/RUNTIME_FILE into rt; 0 and why on failure. */
int runtime_read(const char *resources, struct runtime *rt, char *why, size_t size);

/* Apply ENV_PYTHON and ENV_PACKAGES (if set) to rt; 0 and why if either names nothing
 * usable. */
int runtime_relocate(struct runtime *rt, char *why, size_t size);

/* Start Python (the recorded or relocated one), or join the process's own, then import the
 * FMU's slave module with the package folders and resources on sys.path. Returns 1 with
 * the GIL released; *own says whether this call started the interpreter. 0 and why on
 * failure. Call once per shim copy, under the process lock. */
int python_start(const struct runtime *rt, const char *resources, int *own, char *why,
                 size_t size);

#endif
