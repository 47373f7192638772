/*
 * ResourceProbe: the least FMI 2.0 co-simulation binary that reads a file from its
 * resources folder, for the C host's tests on linux64 and win64 (under wine).
 *
 * fmi2Instantiate turns fmuResourceLocation into a path as a Windows or POSIX FMU must
 * (RFC 3986 file URI: "file:///C:/x/resources" -> "C:/x/resources" on Windows,
 * "file:///x/resources" -> "/x/resources" elsewhere, "file://host/share" -> a UNC path
 * on Windows; %XX decoded), reads the number in RESOURCES/probe.txt and returns NULL,
 * with one logged line naming the path, when it cannot. The output vr 0 is the number,
 * vr 1 the value set on the input vr 2 (so a host's SetReal/GetReal round trip shows).
 * Only the functions the host uses are exported; no modelDescription is needed.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef struct {
    fmi2CallbackFunctions cb;
    char name[256];
    double number, input;
} Probe;

static int hex(int c) {
    return c >= '0' && c <= '9' ? c - '0' : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                          : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
}

/* The path of a file URI, or -1 if uri is not one. */
static int uri_path(const char *uri, char *path, size_t size) {
    if (uri == NULL || strncmp(uri, "file:", 5) != 0) return -1;
    const char *p = uri + 5;
    size_t n = 0;
    if (strncmp(p, "///", 3) == 0) {
        p += 2; /* the path's own "/" stays ... */
#ifdef _WIN32
        if (p[1] && p[2] == ':') p++; /* ... except before a drive letter */
#endif
    } else if (strncmp(p, "//", 2) == 0) {
#ifndef _WIN32
        return -1; /* file://server/share: //server/share on Windows only */
#endif
    }
    for (; *p && n + 1 < size; p++) {
        if (*p == '%' && hex(p[1]) >= 0 && hex(p[2]) >= 0) {
            path[n++] = (char)(hex(p[1]) * 16 + hex(p[2]));
            p += 2;
        } else {
            path[n++] = *p;
        }
    }
    path[n] = '\0';
    return *p ? -1 : 0;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging) {
    (void)type, (void)guid, (void)visible;
    char folder[4096], file[4200];
    if (uri_path(resources, folder, sizeof folder) != 0) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "ResourceProbe: not a file URI: %s", resources ? resources : "(NULL)");
        return NULL;
    }
    snprintf(file, sizeof file, "%s/probe.txt", folder);
    FILE *f = fopen(file, "r");
    double number = 0.0;
    int read = f != NULL && fscanf(f, "%lf", &number) == 1;
    if (f) fclose(f);
    if (!read) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                   "ResourceProbe: cannot read a number from %s (URI %s)", file, resources);
        return NULL;
    }
    if (logging)
        cb->logger(cb->componentEnvironment, name, fmi2OK, "logEvents",
                   "ResourceProbe: URI %s, file %s", resources, file);
    Probe *probe = cb->allocateMemory(1, sizeof *probe);
    if (probe == NULL) return NULL;
    probe->cb = *cb;
    snprintf(probe->name, sizeof probe->name, "%s", name);
    probe->number = number;
    return probe;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) ((Probe *)c)->cb.freeMemory(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean a, fmi2Real b, fmi2Real t0,
                               fmi2Boolean d, fmi2Real e) {
    (void)c, (void)a, (void)b, (void)t0, (void)d, (void)e;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return c ? fmi2OK : fmi2Error; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return c ? fmi2OK : fmi2Error; }
fmi2Status fmi2Terminate(fmi2Component c) { return c ? fmi2OK : fmi2Error; }

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != 2) return fmi2Error;
        ((Probe *)c)->input = value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    for (size_t k = 0; k < n; k++) {
        if (vr[k] > 1) return fmi2Error;
        value[k] = vr[k] == 0 ? ((Probe *)c)->number : ((Probe *)c)->input;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    (void)c, (void)vr, (void)value;
    return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    (void)c, (void)vr, (void)value;
    return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    (void)c, (void)vr, (void)value;
    return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set_prior) {
    (void)t, (void)no_set_prior;
    return c && h > 0.0 ? fmi2OK : fmi2Error;
}
