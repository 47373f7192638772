/*
 * The few runtime functions numba's compiled kernels may call, for the standalone FMUs.
 *
 * numba's machine code keeps references to its runtime (reference counts of the arrays
 * it allocates, NRT_*), to its helper library (numba_*) and, on its error path, to the
 * Python C API (Py*). The kernels of this project allocate nothing (every array is a view
 * of a buffer of the FMU), and a kernel that raises has failed: so these stand-ins count
 * nothing, and record the failure, thread by thread, for the FMI layer to report
 * (msds_rt_take_error). The build renames the symbols msds_rt_<name>
 * (fmus/standalone/kernel_objects.py); none is exported from the FMU's library.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "numba_runtime.h"

#include <math.h>

/* one failure record per thread (gcc and mingw-w64: __thread, emulated TLS on Windows) */
#define MSDS_THREAD __thread

static MSDS_THREAD int g_failed;
static MSDS_THREAD char g_message[256];

static void record(const char *what, const char *detail) {
    if (g_failed) return; /* keep the first failure */
    g_failed = 1;
    snprintf(g_message, sizeof g_message, "%s%s%s", what, detail ? ": " : "", detail ? detail : "");
}

int msds_rt_take_error(char *message, size_t size) {
    int failed = g_failed;
    if (failed && message && size) snprintf(message, size, "%s", g_message);
    g_failed = 0;
    g_message[0] = '\0';
    return failed;
}

/* a non-NULL handle for the objects numba's error path builds and releases */
static char g_object[16];
void *msds_rt_PyExc_RuntimeError = g_object;
void *msds_rt_PyExc_ValueError = g_object;
void *msds_rt_PyExc_ZeroDivisionError = g_object;
void *msds_rt_PyExc_SystemError = g_object;
void *msds_rt_PyExc_TypeError = g_object;
void *msds_rt_PyExc_IndexError = g_object;
void *msds_rt_PyExc_AssertionError = g_object;
void *msds_rt_PyExc_StopIteration = g_object;
void *msds_rt_PyExc_OverflowError = g_object;
void *msds_rt_PyExc_KeyError = g_object;

int msds_rt_numba_gil_ensure(void *state) { (void)state; return 0; }
void msds_rt_numba_gil_release(void *state) { (void)state; }
void *msds_rt_PyUnicode_FromString(const char *text) { (void)text; return g_object; }
void *msds_rt_PyBytes_FromStringAndSize(const char *text, intptr_t size) {
    (void)text; (void)size; return g_object;
}
void msds_rt_Py_DecRef(void *object) { (void)object; }
void msds_rt_PyErr_Clear(void) {}
void msds_rt_PyErr_SetString(void *type, const char *message) {
    (void)type;
    record("the kernel raised an error", message);
}
void msds_rt_PyErr_SetNone(void *type) {
    (void)type;
    record("the kernel raised an exception", NULL);
}
void msds_rt_PyErr_WriteUnraisable(void *object) {
    (void)object;
    record("the kernel raised an exception", NULL);
}
void *msds_rt_numba_unpickle(const char *data, int size, const char *hash) {
    (void)data; (void)size; (void)hash; return g_object;
}
void *msds_rt_numba_runtime_build_excinfo_struct(void *a, void *b) {
    (void)a; (void)b; return g_object;
}
void msds_rt_numba_do_raise(void *excinfo) {
    (void)excinfo;
    record("the kernel raised an exception", NULL);
}
void msds_rt_NRT_Free(void *pointer) { (void)pointer; }
void msds_rt_NRT_MemInfo_call_dtor(void *meminfo) {
    (void)meminfo;
    record("the kernel released an array it does not own", NULL);
}

/* hypot, exp, log and pow for the kernels, bound on Linux to glibc's first version of each
 * (GLIBC_2.2.5): the default ones (hypot 2.35; exp, log, pow 2.29) would make the FMU need
 * that glibc. The old versions are wrappers of the same functions (errno handling aside):
 * the same results, bit for bit (tested against the pythonfmu FMUs). */
#if defined(__linux__) && defined(__x86_64__)
__asm__(".symver hypot,hypot@GLIBC_2.2.5");
__asm__(".symver exp,exp@GLIBC_2.2.5");
__asm__(".symver log,log@GLIBC_2.2.5");
__asm__(".symver pow,pow@GLIBC_2.2.5");
#endif
double msds_rt_hypot(double x, double y) { return hypot(x, y); }
double msds_rt_exp(double x) { return exp(x); }
double msds_rt_log(double x) { return log(x); }
double msds_rt_pow(double x, double y) { return pow(x, y); }
