/*
 * FMI 2.0 co-simulation interface of the standalone FMUs: no Python, no file outside the FMU.
 *
 * One source for the DualRotor, AMB and Controller FMUs. What a unit computes is its entry
 * kernels (numba's machine code of the project's kernels, fmus/standalone/kernel_objects.py)
 * applied to buffers the project's Python prepared at build time (resources/model_data.bin,
 * model_data.c). This layer keeps the variables, picks the configuration the parameters
 * name, checks that every other parameter is one this build can honour, copies the
 * configuration's buffers into the instance and calls the entries:
 *   init  - when initialisation ends (fmi2ExitInitializationMode),
 *   start - before the first step, when the communication step is known,
 *   step  - at every fmi2DoStep.
 * Every refusal is one line to the host's logger naming the variable, file or call.
 * This file: logging, the resource location, instantiation and the life cycle; the
 * configuration and the entry calls are configuration.c, the variables fmi2_variables.c.
 * Instances share nothing but the read-only model data of their own instance: thread
 * safe across instances, as FMI asks.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"
#include "numba_runtime.h"

#define MODEL_DATA_FILE "model_data.bin"
#define MAX_PATH_CHARS 4096

void instance_log(const Instance *in, fmi2Status status, const char *format, ...) {
    if (!in->callbacks.logger || (status == fmi2OK && !in->logging)) return;
    char line[1024];
    va_list ap;
    va_start(ap, format);
    vsnprintf(line, sizeof line, format, ap);
    va_end(ap);
    const char *category = status == fmi2Error ? "logStatusError"
                           : status == fmi2Fatal ? "logStatusFatal"
                           : status == fmi2Warning ? "logStatusWarning" : "logAll";
    /* the message is the format (hosts that do not format, fmpy's among them, show it as
     * it is), with every '%' doubled so that those that format print it once */
    char escaped[2 * sizeof line];
    size_t n = 0;
    for (const char *p = line; *p && n + 2 < sizeof escaped; p++) {
        escaped[n++] = *p;
        if (*p == '%') escaped[n++] = '%';
    }
    escaped[n] = '\0';
    in->callbacks.logger(in->callbacks.componentEnvironment, in->name, status, category,
                         escaped);
}

fmi2Status instance_fail(Instance *in, const char *format, ...) {
    char line[1024];
    va_list ap;
    va_start(ap, format);
    vsnprintf(line, sizeof line, format, ap);
    va_end(ap);
    in->phase = FAILED;
    instance_log(in, fmi2Error, "%s", line);
    return fmi2Error;
}

fmi2Status instance_require(Instance *in, int allowed, const char *function) {
    static const int bit[] = {1, 2, 4, 8, 16};
    if (!in) return fmi2Error;
    if (bit[in->phase] & allowed) return fmi2OK;
    instance_log(in, fmi2Error, "%s: not allowed in this state of the instance%s", function,
          in->phase == FAILED ? " (it failed before)" : "");
    return fmi2Error;
}


/* ---- the resource location: file:///path, file:/path, file://host/path; %XX decoded ---- */
static int resource_path(const char *uri, char *out, size_t size) {
    if (!uri || strncmp(uri, "file:", 5) != 0) return -1;
    const char *p = uri + 5;
    if (strncmp(p, "///", 3) == 0) p += 2;
    else if (strncmp(p, "//localhost/", 12) == 0) p += 11;
    else if (strncmp(p, "//", 2) == 0) return -1; /* another host */
#if defined(_WIN32)
    if (p[0] == '/' && p[1] && p[2] == ':') p++; /* /C:/dir -> C:/dir */
#endif
    size_t n = 0;
    for (; *p && n + 1 < size; p++) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            out[n++] = (char)strtol(hex, NULL, 16);
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    if (*p) return -1;
    while (n > 0 && (out[n - 1] == '/' || out[n - 1] == '\\')) n--;
    out[n] = '\0';
    return n > 0 ? 0 : -1;
}

char *copy_text(const char *s) {
    size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c) memcpy(c, s, n);
    return c;
}

static void reset_values(Instance *in) {
    for (uint32_t vr = 0; vr < in->data.n_vars; vr++) {
        const Variable *v = &in->data.vars[vr];
        in->real[vr] = v->type == VAR_REAL ? v->real : NAN;
        in->integer[vr] = v->integer;
        free(in->string[vr]);
        in->string[vr] = v->type == VAR_STRING ? copy_text(v->string ? v->string : "") : NULL;
    }
    free_buffers(in);
    in->phase = INSTANTIATED;
    in->started = 0;
    in->time_s = in->start_time_s = 0.0;
    in->first_step_s = NAN;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)visible;
    Instance *in = calloc(1, sizeof *in);
    if (!in) return NULL;
    in->name = copy_text(instanceName ? instanceName : "?");
    if (functions) in->callbacks = *functions;
    in->logging = loggingOn;
    char folder[MAX_PATH_CHARS], path[MAX_PATH_CHARS + 32], error[MAX_PATH_CHARS + 128];
    const char *refused = NULL;
    if (fmuType != fmi2CoSimulation) {
        refused = "fmi2Instantiate: this FMU is for co-simulation only (fmuType must be "
                  "fmi2CoSimulation)";
    } else if (resource_path(fmuResourceLocation, folder, sizeof folder) != 0) {
        snprintf(error, sizeof error, "fmi2Instantiate: fmuResourceLocation must be a file: URI "
                 "of the FMU's resources folder on this machine, got %s",
                 fmuResourceLocation ? fmuResourceLocation : "NULL");
        refused = error;
    } else {
        snprintf(path, sizeof path, "%s/%s", folder, MODEL_DATA_FILE);
        if (model_data_read(path, &in->data, error, sizeof error) != 0) {
            refused = error;
        } else if (!fmuGUID || strcmp(fmuGUID, in->data.guid) != 0) {
            snprintf(error, sizeof error, "fmi2Instantiate: fmuGUID %s is not this FMU's (%s): "
                     "the modelDescription.xml and the binary come from different builds",
                     fmuGUID ? fmuGUID : "NULL", in->data.guid);
            refused = error;
        }
    }
    if (!refused) {
        uint32_t n = in->data.n_vars;
        in->real = calloc(n ? n : 1, sizeof *in->real);
        in->integer = calloc(n ? n : 1, sizeof *in->integer);
        in->string = calloc(n ? n : 1, sizeof *in->string);
        if (!in->real || !in->integer || !in->string) refused = "fmi2Instantiate: out of memory";
    }
    if (refused) {
        instance_log(in, fmi2Error, "%s", refused);
        model_data_free(&in->data);
        free(in->real);
        free(in->integer);
        free(in->string);
        free(in->name);
        free(in);
        return NULL;
    }
    reset_values(in);
    instance_log(in, fmi2OK, "instantiated %s (%u variables, %u configurations)",
          in->data.model_identifier, in->data.n_vars, in->data.n_configs);
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *in = c;
    if (!in) return;
    free_buffers(in);
    for (uint32_t vr = 0; in->string && vr < in->data.n_vars; vr++) free(in->string[vr]);
    free(in->string);
    free(in->integer);
    free(in->real);
    model_data_free(&in->data);
    free(in->name);
    free(in);
}

/* ---- life cycle ---- */
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *in = c;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (instance_require(in, IN_INSTANTIATED, "fmi2SetupExperiment") != fmi2OK) return fmi2Error;
    if (!isfinite(startTime)) return instance_fail(in, "fmi2SetupExperiment: startTime must be finite");
    in->start_time_s = in->time_s = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *in = c;
    if (instance_require(in, IN_INSTANTIATED, "fmi2EnterInitializationMode") != fmi2OK) return fmi2Error;
    in->phase = INITIALISATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *in = c;
    if (instance_require(in, IN_INIT, "fmi2ExitInitializationMode") != fmi2OK) return fmi2Error;
    const Configuration *k = select_configuration(in);
    if (!k || check_parameters(in, k) != 0) return fmi2Error;
    if (prepare_buffers(in, k) != 0) return instance_fail(in, "fmi2ExitInitializationMode: out of memory");
    set_role(in, ROLE_START_TIME, in->start_time_s);
    set_role(in, ROLE_TIME, in->start_time_s);
    if (call_entry(in, ENTRY_INIT, "fmi2ExitInitializationMode") != fmi2OK) return fmi2Error;
    in->phase = STEPPING;
    instance_log(in, fmi2OK, "configuration %s", k->label);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *in = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (instance_require(in, IN_STEPPING, "fmi2DoStep") != fmi2OK) return fmi2Error;
    double t = currentCommunicationPoint, h = communicationStepSize;
    in->time_s = t;
    if (!isfinite(t) || !(h > 0.0) || !isfinite(h))
        return instance_fail(in, "fmi2DoStep: the communication point must be finite and the step > 0, "
                    "got t = %.17g s, h = %.17g s", t, h);
    if (in->started && in->config->fixed_step &&
        fabs(h - in->first_step_s) > 1e-9 * fabs(in->first_step_s))
        return instance_fail(in, "fmi2DoStep: communication step changed from %.17g to %.17g s; this "
                    "unit needs a fixed step", in->first_step_s, h);
    set_role(in, ROLE_TIME, t);
    set_role(in, ROLE_STEP, h);
    if (!in->started) {
        in->first_step_s = h;
        if (call_entry(in, ENTRY_START, "fmi2DoStep") != fmi2OK) return fmi2Error;
        in->started = 1;
    }
    if (call_entry(in, ENTRY_STEP, "fmi2DoStep") != fmi2OK) return fmi2Error;
    in->time_s = t + h;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *in = c;
    if (instance_require(in, IN_STEPPING | IN_INIT | IN_FAILED, "fmi2Terminate") != fmi2OK)
        return fmi2Error;
    in->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *in = c;
    if (!in) return fmi2Error;
    reset_values(in);
    return fmi2OK;
}

