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
 * Instances share nothing but the read-only model data of their own instance: thread
 * safe across instances, as FMI asks.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_data.h"
#include "numba_runtime.h"

#define MODEL_DATA_FILE "model_data.bin"
#define MAX_PATH_CHARS 4096

typedef enum { INSTANTIATED, INITIALISATION, STEPPING, TERMINATED, FAILED } Phase;

typedef struct {
    char *name;
    fmi2CallbackFunctions callbacks;
    int logging;
    ModelData data;
    Phase phase;
    double *real;        /* by value reference (NaN where not Real) */
    int64_t *integer;    /* Integer and Boolean, by value reference */
    char **string;       /* String, by value reference */
    const Configuration *config;
    void **buffers;      /* the configuration's buffers, this instance's copies */
    double time_s, step_s, start_time_s, first_step_s;
    int started;
    void **args[ENTRY_COUNT];
    int64_t *dims[ENTRY_COUNT];
} Instance;

static const char *status_name(fmi2Status s) {
    static const char *names[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    return (unsigned)s < 6 ? names[s] : "?";
}

static void logf_(const Instance *in, fmi2Status status, const char *format, ...) {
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
    (void)status_name;
}

static fmi2Status fail(Instance *in, const char *format, ...) {
    char line[1024];
    va_list ap;
    va_start(ap, format);
    vsnprintf(line, sizeof line, format, ap);
    va_end(ap);
    in->phase = FAILED;
    logf_(in, fmi2Error, "%s", line);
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

static char *copy_text(const char *s) {
    size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c) memcpy(c, s, n);
    return c;
}

static void free_buffers(Instance *in) {
    if (in->buffers && in->config) {
        for (uint32_t j = 0; j < in->config->n_buffers; j++)
            if (in->config->buffers[j].role != ROLE_VALUES) free(in->buffers[j]);
    }
    free(in->buffers);
    in->buffers = NULL;
    for (int e = 0; e < ENTRY_COUNT; e++) {
        free(in->args[e]);
        free(in->dims[e]);
        in->args[e] = NULL;
        in->dims[e] = NULL;
    }
    in->config = NULL;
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
        logf_(in, fmi2Error, "%s", refused);
        model_data_free(&in->data);
        free(in->real);
        free(in->integer);
        free(in->string);
        free(in->name);
        free(in);
        return NULL;
    }
    reset_values(in);
    logf_(in, fmi2OK, "instantiated %s (%u variables, %u configurations)",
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

/* ---- configuration and parameters ---- */
static int same_value(const Instance *in, uint32_t vr, double real, int64_t integer,
                      const char *string) {
    switch (in->data.vars[vr].type) {
    case VAR_REAL: return memcmp(&in->real[vr], &real, sizeof real) == 0 || in->real[vr] == real;
    case VAR_STRING: return strcmp(in->string[vr] ? in->string[vr] : "", string ? string : "") == 0;
    default: return in->integer[vr] == integer;
    }
}

static void value_text(const Instance *in, uint32_t vr, double real, int64_t integer,
                       const char *string, char *out, size_t size) {
    switch (in->data.vars[vr].type) {
    case VAR_REAL: snprintf(out, size, "%.17g", real); break;
    case VAR_STRING: snprintf(out, size, "\"%s\"", string ? string : ""); break;
    case VAR_BOOLEAN: snprintf(out, size, "%s", integer ? "true" : "false"); break;
    default: snprintf(out, size, "%lld", (long long)integer);
    }
}

static const Configuration *select_configuration(Instance *in) {
    const ModelData *m = &in->data;
    for (uint32_t j = 0; j < m->n_configs; j++) {
        const Configuration *k = &m->configs[j];
        uint32_t i = 0;
        for (; i < k->n_keys; i++)
            if (!same_value(in, k->keys[i].vr, k->keys[i].real, k->keys[i].integer,
                            k->keys[i].string))
                break;
        if (i == k->n_keys) return k;
    }
    /* name the first key that matched no configuration, with the values that exist */
    const Configuration *k0 = &m->configs[0];
    for (uint32_t i = 0; i < k0->n_keys; i++) {
        uint32_t vr = k0->keys[i].vr;
        char got[512], built[2048] = "", one[512];
        value_text(in, vr, in->real[vr], in->integer[vr], in->string[vr], got, sizeof got);
        for (uint32_t j = 0; j < m->n_configs; j++) {
            const Key *key = &m->configs[j].keys[i];
            value_text(in, vr, key->real, key->integer, key->string, one, sizeof one);
            if (!strstr(built, one)) {
                if (built[0]) strncat(built, ", ", sizeof built - strlen(built) - 1);
                strncat(built, one, sizeof built - strlen(built) - 1);
            }
        }
        fail(in, "fmi2ExitInitializationMode: parameter %s = %s: this standalone FMU was built "
             "for %s only", m->vars[vr].name, got, built);
        return NULL;
    }
    fail(in, "fmi2ExitInitializationMode: no configuration of this FMU matches its parameters");
    return NULL;
}

static int honoured(const Configuration *k, uint32_t vr) {
    for (uint32_t i = 0; i < k->n_keys; i++)
        if (k->keys[i].vr == vr) return 1;
    for (uint32_t j = 0; j < k->n_buffers; j++)
        if (k->buffers[j].role == ROLE_VARIABLE && k->buffers[j].source_vr == vr) return 1;
    return 0;
}

static int check_parameters(Instance *in, const Configuration *k) {
    for (uint32_t vr = 0; vr < in->data.n_vars; vr++) {
        const Variable *v = &in->data.vars[vr];
        if (v->causality != CAUSALITY_PARAMETER || honoured(k, vr)) continue;
        if (same_value(in, vr, v->real, v->integer, v->string)) continue;
        char got[512], built[512];
        value_text(in, vr, in->real[vr], in->integer[vr], in->string[vr], got, sizeof got);
        value_text(in, vr, v->real, v->integer, v->string, built, sizeof built);
        fail(in, "fmi2ExitInitializationMode: parameter %s = %s cannot be honoured: this "
             "standalone FMU computed its model data for %s = %s at build time (build it "
             "again for another value: msds build --standalone)", v->name, got, v->name, built);
        return -1;
    }
    return 0;
}

static void *variable_buffer(Instance *in, const Buffer *b) {
    const Variable *v = &in->data.vars[b->source_vr];
    void *p = malloc(8);
    if (!p) return NULL;
    if (b->dtype == DTYPE_F64) {
        double x = v->type == VAR_REAL ? in->real[b->source_vr]
                                       : (double)in->integer[b->source_vr];
        memcpy(p, &x, 8);
    } else if (b->dtype == DTYPE_I64) {
        int64_t x = v->type == VAR_REAL ? (int64_t)in->real[b->source_vr]
                                        : in->integer[b->source_vr];
        memcpy(p, &x, 8);
    } else {
        *(uint8_t *)p = v->type == VAR_REAL ? in->real[b->source_vr] != 0.0
                                            : in->integer[b->source_vr] != 0;
    }
    return p;
}

static int prepare_buffers(Instance *in, const Configuration *k) {
    in->config = k;
    in->buffers = calloc(k->n_buffers ? k->n_buffers : 1, sizeof *in->buffers);
    if (!in->buffers) return -1;
    for (uint32_t j = 0; j < k->n_buffers; j++) {
        const Buffer *b = &k->buffers[j];
        switch (b->role) {
        case ROLE_VALUES: in->buffers[j] = in->real; break;
        case ROLE_DATA:
            in->buffers[j] = malloc(b->bytes ? b->bytes : 1);
            if (in->buffers[j] && b->bytes) memcpy(in->buffers[j], b->data, b->bytes);
            break;
        case ROLE_VARIABLE: in->buffers[j] = variable_buffer(in, b); break;
        default: in->buffers[j] = calloc(1, 8); /* time, step, start time: set before calls */
        }
        if (!in->buffers[j]) return -1;
    }
    if (in->data.n_vars) { /* the calculated parameters of this configuration */
        for (uint32_t j = 0; j < k->n_calculated; j++)
            in->real[k->calculated_vr[j]] = k->calculated[j];
    }
    for (int e = 0; e < ENTRY_COUNT; e++) {
        const Entry *entry = &k->entries[e];
        size_t n_dims = 0;
        for (uint32_t a = 0; a < entry->n_args; a++)
            n_dims += k->buffers[ARG_BUFFER(entry->args[a])].ndim;
        in->args[e] = calloc(entry->n_args ? entry->n_args : 1, sizeof(void *));
        in->dims[e] = calloc(n_dims ? n_dims : 1, sizeof(int64_t));
        if (!in->args[e] || !in->dims[e]) return -1;
        size_t at = 0;
        for (uint32_t a = 0; a < entry->n_args; a++) {
            const Buffer *b = &k->buffers[ARG_BUFFER(entry->args[a])];
            in->args[e][a] = in->buffers[ARG_BUFFER(entry->args[a])];
            if (!(entry->args[a] & ARG_SCALAR))
                for (int d = 0; d < b->ndim; d++) in->dims[e][at++] = b->dims[d];
        }
    }
    return 0;
}

static void set_role(Instance *in, int role, double value) {
    for (uint32_t j = 0; j < in->config->n_buffers; j++)
        if (in->config->buffers[j].role == role) memcpy(in->buffers[j], &value, 8);
}

static fmi2Status call_entry(Instance *in, int which, const char *function) {
    const Entry *e = &in->config->entries[which];
    if (e->kernel < 0) return fmi2OK;
    int64_t status = msds_entries[e->kernel](in->args[which], in->dims[which]);
    char message[256];
    if (msds_rt_take_error(message, sizeof message))
        return fail(in, "%s at t = %.17g s: %s", function, in->time_s, message);
    if (status == 0) return fmi2OK;
    for (uint32_t j = 0; j < e->n_status; j++)
        if (e->status[j].code == status)
            return fail(in, "%s at t = %.17g s: %s", function, in->time_s, e->status[j].text);
    return fail(in, "%s at t = %.17g s: the kernel returned status %lld", function, in->time_s,
                (long long)status);
}

/* ---- life cycle ---- */
static fmi2Status require(Instance *in, int allowed, const char *function) {
    static const int bit[] = {1, 2, 4, 8, 16};
    if (!in) return fmi2Error;
    if (bit[in->phase] & allowed) return fmi2OK;
    logf_(in, fmi2Error, "%s: not allowed in this state of the instance%s", function,
          in->phase == FAILED ? " (it failed before)" : "");
    return fmi2Error;
}
#define IN_INSTANTIATED 1
#define IN_INIT 2
#define IN_STEPPING 4
#define IN_TERMINATED 8
#define IN_FAILED 16

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *in = c;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (require(in, IN_INSTANTIATED, "fmi2SetupExperiment") != fmi2OK) return fmi2Error;
    if (!isfinite(startTime)) return fail(in, "fmi2SetupExperiment: startTime must be finite");
    in->start_time_s = in->time_s = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *in = c;
    if (require(in, IN_INSTANTIATED, "fmi2EnterInitializationMode") != fmi2OK) return fmi2Error;
    in->phase = INITIALISATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *in = c;
    if (require(in, IN_INIT, "fmi2ExitInitializationMode") != fmi2OK) return fmi2Error;
    const Configuration *k = select_configuration(in);
    if (!k || check_parameters(in, k) != 0) return fmi2Error;
    if (prepare_buffers(in, k) != 0) return fail(in, "fmi2ExitInitializationMode: out of memory");
    set_role(in, ROLE_START_TIME, in->start_time_s);
    set_role(in, ROLE_TIME, in->start_time_s);
    if (call_entry(in, ENTRY_INIT, "fmi2ExitInitializationMode") != fmi2OK) return fmi2Error;
    in->phase = STEPPING;
    logf_(in, fmi2OK, "configuration %s", k->label);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *in = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (require(in, IN_STEPPING, "fmi2DoStep") != fmi2OK) return fmi2Error;
    double t = currentCommunicationPoint, h = communicationStepSize;
    in->time_s = t;
    if (!isfinite(t) || !(h > 0.0) || !isfinite(h))
        return fail(in, "fmi2DoStep: the communication point must be finite and the step > 0, "
                    "got t = %.17g s, h = %.17g s", t, h);
    if (in->started && in->config->fixed_step &&
        fabs(h - in->first_step_s) > 1e-9 * fabs(in->first_step_s))
        return fail(in, "fmi2DoStep: communication step changed from %.17g to %.17g s; this "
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
    if (require(in, IN_STEPPING | IN_INIT | IN_FAILED, "fmi2Terminate") != fmi2OK)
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

/* ---- variables ---- */
static int writable(Instance *in, const Variable *v) {
    if (v->causality == CAUSALITY_INPUT) return 1;
    if (v->causality == CAUSALITY_PARAMETER)
        return in->phase == INSTANTIATED || in->phase == INITIALISATION;
    return 0;
}

static fmi2Status check_refs(Instance *in, const fmi2ValueReference vr[], size_t n, int type,
                             int set, const char *function) {
    if (require(in, IN_INSTANTIATED | IN_INIT | IN_STEPPING | IN_TERMINATED, function) != fmi2OK)
        return fmi2Error;
    if (n > 0 && !vr) return fail(in, "%s: vr is NULL", function);
    for (size_t j = 0; j < n; j++) {
        if (vr[j] >= in->data.n_vars)
            return fail(in, "%s: unknown value reference %u (this FMU has %u variables)",
                        function, vr[j], in->data.n_vars);
        const Variable *v = &in->data.vars[vr[j]];
        if (v->type != type)
            return fail(in, "%s: variable %s (value reference %u) is not of this type",
                        function, v->name, vr[j]);
        if (set && !writable(in, v))
            return fail(in, "%s: variable %s cannot be set %s", function, v->name,
                        v->causality == CAUSALITY_PARAMETER ? "after initialisation"
                                                            : "(it is computed by the FMU)");
    }
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *in = c;
    if (check_refs(in, vr, nvr, VAR_REAL, 0, "fmi2GetReal") != fmi2OK) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) value[j] = in->real[vr[j]];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    Instance *in = c;
    if (check_refs(in, vr, nvr, VAR_INTEGER, 0, "fmi2GetInteger") != fmi2OK) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) value[j] = (fmi2Integer)in->integer[vr[j]];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    Instance *in = c;
    if (check_refs(in, vr, nvr, VAR_BOOLEAN, 0, "fmi2GetBoolean") != fmi2OK) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) value[j] = in->integer[vr[j]] ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    Instance *in = c;
    if (check_refs(in, vr, nvr, VAR_STRING, 0, "fmi2GetString") != fmi2OK) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) value[j] = in->string[vr[j]];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *in = c;
    if (check_refs(in, vr, nvr, VAR_REAL, 1, "fmi2SetReal") != fmi2OK) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) in->real[vr[j]] = value[j];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    Instance *in = c;
    if (check_refs(in, vr, nvr, VAR_INTEGER, 1, "fmi2SetInteger") != fmi2OK) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) in->integer[vr[j]] = value[j];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    Instance *in = c;
    if (check_refs(in, vr, nvr, VAR_BOOLEAN, 1, "fmi2SetBoolean") != fmi2OK) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) in->integer[vr[j]] = value[j] ? 1 : 0;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    Instance *in = c;
    if (check_refs(in, vr, nvr, VAR_STRING, 1, "fmi2SetString") != fmi2OK) return fmi2Error;
    for (size_t j = 0; j < nvr; j++) {
        char *copy = copy_text(value[j] ? value[j] : "");
        if (!copy) return fail(in, "fmi2SetString: out of memory");
        free(in->string[vr[j]]);
        in->string[vr[j]] = copy;
    }
    return fmi2OK;
}

/* ---- the rest of the interface ---- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *in = c;
    (void)nCategories; (void)categories;
    if (!in) return fmi2Error;
    in->logging = loggingOn;
    return fmi2OK;
}

static fmi2Status unsupported(fmi2Component c, const char *function) {
    Instance *in = c;
    if (!in) return fmi2Error;
    logf_(in, fmi2Error, "%s: not supported by this FMU (see its modelDescription.xml)",
          function);
    return fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s; return unsupported(c, "fmi2GetFMUstate");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    (void)s; return unsupported(c, "fmi2SetFMUstate");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s; return unsupported(c, "fmi2FreeFMUstate");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n; return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n; return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                   fmi2FMUstate *s) {
    (void)b; (void)n; (void)s; return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)k; (void)v; return unsupported(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    Instance *in = c;
    if (in && k == fmi2LastSuccessfulTime) {
        *v = in->time_s;
        return fmi2OK;
    }
    return unsupported(c, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)k; (void)v; return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)k; (void)v; return unsupported(c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)k; (void)v; return unsupported(c, "fmi2GetStringStatus");
}
