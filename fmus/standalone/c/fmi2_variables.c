/*
 * The variables of a standalone FMU's instance (fmi2Get/Set*) and the rest of the FMI 2.0
 * co-simulation interface: what this FMU does not support is refused with one logged line.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"
#include "numba_runtime.h"

/* ---- variables ---- */
static int writable(Instance *in, const Variable *v) {
    if (v->causality == CAUSALITY_INPUT) return 1;
    if (v->causality == CAUSALITY_PARAMETER)
        return in->phase == INSTANTIATED || in->phase == INITIALISATION;
    return 0;
}

static fmi2Status check_refs(Instance *in, const fmi2ValueReference vr[], size_t n, int type,
                             int set, const char *function) {
    if (instance_require(in, IN_INSTANTIATED | IN_INIT | IN_STEPPING | IN_TERMINATED, function) != fmi2OK)
        return fmi2Error;
    if (n > 0 && !vr) return instance_fail(in, "%s: vr is NULL", function);
    for (size_t j = 0; j < n; j++) {
        if (vr[j] >= in->data.n_vars)
            return instance_fail(in, "%s: unknown value reference %u (this FMU has %u variables)",
                        function, vr[j], in->data.n_vars);
        const Variable *v = &in->data.vars[vr[j]];
        if (v->type != type)
            return instance_fail(in, "%s: variable %s (value reference %u) is not of this type",
                        function, v->name, vr[j]);
        if (set && !writable(in, v))
            return instance_fail(in, "%s: variable %s cannot be set %s", function, v->name,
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
        if (!copy) return instance_fail(in, "fmi2SetString: out of memory");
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
    instance_log(in, fmi2Error, "%s: not supported by this FMU (see its modelDescription.xml)",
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
