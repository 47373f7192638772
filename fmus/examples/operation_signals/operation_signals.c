/*
 * OperationSignals -- the operation signals of an MSDS scenario as an FMU: FMI 2.0
 * Co-Simulation, no inputs, plain C (gnu11). It stands for the co-simulation master's
 * pseudo unit `operation` (scenarios/runs/units_setup.py, operation_signals) when the
 * system is exported as an SSP and run in another engine.
 *
 * Outputs (value reference in brackets; the XML index is the value reference + 1):
 *   omega_inner [0] rad/s   inner-rotor speed
 *   omega_outer [1] rad/s   outer-rotor speed = speed_ratio * omega_inner
 *   load_force  [2] N       static disk load = load_magnitude * ramp
 * Parameters (fixed: set them before fmi2ExitInitializationMode):
 *   omega_inner_0  [3]  rad/s  constant speed, or the speed before the run-up (200)
 *   speed_ratio    [4]  -      r_s                                            (1.2)
 *   run_up         [5]  Boolean: a linear run-up of omega_inner               (false)
 *   run_up_to      [6]  rad/s  speed at the end of the run-up                 (0)
 *   run_up_start   [7]  s      start of the run-up                            (0)
 *   run_up_time    [8]  s      duration of the run-up, > 0 with run_up        (0)
 *   load_magnitude [9]  N      load once ramped up, >= 0                      (0)
 *   load_start     [10] s      start of the half-cosine load ramp             (0)
 *   load_ramp_time [11] s      duration of the ramp, >= 0 (0 = a step)        (0.2)
 *
 * The signals at time t, with w0 = omega_inner_0, w1 = run_up_to, ta = run_up_start,
 * tr = run_up_time, F = load_magnitude, ts = load_start, T = load_ramp_time:
 *   wi = w0                                  if not run_up or t <= ta
 *   wi = w1                                  if t >= ta + tr
 *   wi = w0 + (w1 - w0) * (t - ta) / tr      otherwise
 *   omega_inner = wi,  omega_outer = speed_ratio * wi,
 *   s  = 0 if t < ts;  1 if T == 0 or t >= ts + T;
 *        0.5 * (1 - cos(pi * (t - ts) / T)) otherwise
 *   load_force = F * s.
 * These are the operations of the master's operation_signals and of
 * rotor_fe.loads.half_cosine_ramp, in the same order and in double precision, so the
 * FMU gives the master's values bit for bit; compile without -ffast-math and with
 * -ffp-contract=off (no fused multiply-add).
 *
 * Timing. The master evaluates the signals at the START of each communication step
 * (t_k = t0 + k h from the step counter) and hands them to the rotor for that step.
 * This FMU's outputs are the signals at t0 after initialisation (and while in
 * initialisation mode) and at the END of the step after fmi2DoStep(t, h): at
 * t0 + k h where k = round((t + h - t0) / h) if t + h lies within 1e-9 h of that grid
 * point (so the round-off of a host's time t does not enter), else at t + h. Under a
 * Jacobi host (every unit gets the outputs of the last communication point) the rotor
 * so receives during the step from t_k exactly the master's value at t_k. A
 * Gauss-Seidel host that steps this FMU BEFORE the rotor hands the rotor the value at
 * t_k+1, one step early (no difference at constant speed and load); placed after the
 * rotor it gives the master's values again.
 *
 * Checks: exitInitializationMode refuses (fmi2Error) a parameter that is not finite, a
 * negative load_magnitude or load_ramp_time, and run_up_time <= 0 with run_up, naming
 * the variable in the logged message; setting an output, or a parameter after
 * initialisation, is refused; fmi2DoStep refuses h <= 0. Such an error, or a call out
 * of the FMI order, returns fmi2Error and puts the instance in the error state, where
 * it accepts only fmi2Get*, fmi2Reset and fmi2FreeInstance. Errors are always sent to
 * the logger; information messages (category logEvents) only with logging on.
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* Must equal the guid of modelDescription.xml. */
#define SIGNALS_GUID "{5f0276b9-f997-4dd4-8c60-49e582cc538b}"
#define SIGNALS_NAME "OperationSignals"

#define N_OUT 3
#define VR_PAR 3u /* the Real parameters from here, in the order of REAL_PARAMETERS[] */
#define VR_RUN_UP 5u
#define N_VR 12u
/* index into par[] of each Real parameter (the Boolean run_up has no slot there) */
enum { P_W0, P_RATIO, P_W1, P_TA, P_TR, P_FORCE, P_TS, P_RAMP, N_PAR };

/* The value reference of each Real parameter and its name. */
static const struct {
    fmi2ValueReference vr;
    const char *name;
    double start;
} REAL_PARAMETERS[N_PAR] = {
    {3u, "omega_inner_0", 200.0}, {4u, "speed_ratio", 1.2}, {6u, "run_up_to", 0.0},
    {7u, "run_up_start", 0.0},    {8u, "run_up_time", 0.0}, {9u, "load_magnitude", 0.0},
    {10u, "load_start", 0.0},     {11u, "load_ramp_time", 0.2},
};
static const char *const OUTPUT_NAMES[N_OUT] = {"omega_inner", "omega_outer", "load_force"};

enum { CAT_ERROR, CAT_EVENTS, N_CAT };
static const char *const CATEGORIES[N_CAT] = {"logStatusError", "logEvents"};

typedef enum { ST_INSTANTIATED, ST_INITIALISATION, ST_STEPPING, ST_TERMINATED, ST_ERROR } Mode;

typedef struct {
    fmi2CallbackFunctions callbacks;
    int host_memory;
    char *instance_name;
    int logging_on;
    int category_on[N_CAT];
    Mode mode;
    double out[N_OUT];
    double par[N_PAR];
    int run_up;
    double t0, time;
} Signals;

/* -- logging --------------------------------------------------------------------------- */

static void signals_vlog(Signals *s, fmi2Status status, int category, const char *format,
                         va_list args) {
    char text[512];
    if (s == NULL || s->callbacks.logger == NULL)
        return;
    if (status < fmi2Error && !(s->logging_on && s->category_on[category]))
        return;
    vsnprintf(text, sizeof text, format, args);
    s->callbacks.logger(s->callbacks.componentEnvironment, s->instance_name, status,
                        CATEGORIES[category], "%s", text);
}

static void signals_info(Signals *s, const char *format, ...) {
    va_list args;
    va_start(args, format);
    signals_vlog(s, fmi2OK, CAT_EVENTS, format, args);
    va_end(args);
}

/* An error of this instance: logged, the instance goes to the error state. */
static fmi2Status signals_fail(Signals *s, const char *format, ...) {
    va_list args;
    va_start(args, format);
    signals_vlog(s, fmi2Error, CAT_ERROR, format, args);
    va_end(args);
    s->mode = ST_ERROR;
    return fmi2Error;
}

/* A call this FMU does not support (an optional capability): refused, state kept. */
static fmi2Status signals_refuse(Signals *s, const char *function) {
    if (s != NULL && s->callbacks.logger != NULL) {
        char text[160];
        snprintf(text, sizeof text, "%s: %s is not supported by this FMU", SIGNALS_NAME,
                 function);
        s->callbacks.logger(s->callbacks.componentEnvironment, s->instance_name, fmi2Error,
                            CATEGORIES[CAT_ERROR], "%s", text);
    }
    return fmi2Error;
}

static const char *mode_name(Mode mode) {
    switch (mode) {
    case ST_INSTANTIATED: return "instantiated";
    case ST_INITIALISATION: return "initialisation mode";
    case ST_STEPPING: return "step mode";
    case ST_TERMINATED: return "terminated";
    default: return "error state";
    }
}

static fmi2Status wrong_mode(Signals *s, const char *function) {
    if (s->mode == ST_ERROR)
        return signals_fail(s, "%s: %s called in the error state; only fmi2Get*, fmi2Reset "
                            "and fmi2FreeInstance are allowed", SIGNALS_NAME, function);
    return signals_fail(s, "%s: %s is not allowed when the instance is %s", SIGNALS_NAME,
                        function, mode_name(s->mode));
}

/* -- the signals ----------------------------------------------------------------------- */

/* rotor_fe.loads.half_cosine_ramp, operation for operation. */
static double half_cosine_ramp(double t, double start, double ramp_time) {
    if (t < start)
        return 0.0;
    if (ramp_time == 0.0 || t >= start + ramp_time)
        return 1.0;
    return 0.5 * (1.0 - cos(M_PI * (t - start) / ramp_time));
}

/* The outputs at time t (scenarios.runs.units_setup.operation_signals). */
static void evaluate(Signals *s, double t) {
    const double *p = s->par;
    double wi;
    if (!s->run_up || t <= p[P_TA])
        wi = p[P_W0];
    else if (t >= p[P_TA] + p[P_TR])
        wi = p[P_W1];
    else
        wi = p[P_W0] + (p[P_W1] - p[P_W0]) * (t - p[P_TA]) / p[P_TR];
    s->out[0] = wi;
    s->out[1] = p[P_RATIO] * wi;
    s->out[2] = p[P_FORCE] * half_cosine_ramp(t, p[P_TS], p[P_RAMP]);
}

/* End of the step from t: the grid point t0 + k h when t + h is one (to 1e-9 h). */
static double step_end(double t0, double t, double h) {
    const double end = t + h;
    const double k = nearbyint((end - t0) / h);
    const double grid = t0 + k * h;
    return fabs(grid - end) <= 1e-9 * h ? grid : end;
}

static void signals_defaults(Signals *s) {
    int k;
    for (k = 0; k < N_PAR; k++)
        s->par[k] = REAL_PARAMETERS[k].start;
    s->run_up = 0;
    s->t0 = 0.0;
    s->time = 0.0;
    evaluate(s, 0.0);
    s->mode = ST_INSTANTIATED;
}

static int real_parameter_index(fmi2ValueReference vr) {
    int k;
    for (k = 0; k < N_PAR; k++)
        if (REAL_PARAMETERS[k].vr == vr)
            return k;
    return -1;
}

static fmi2Status signals_configure(Signals *s) {
    int k;
    for (k = 0; k < N_PAR; k++) {
        if (!isfinite(s->par[k]))
            return signals_fail(s, "%s: parameter %s must be finite, got %g", SIGNALS_NAME,
                                REAL_PARAMETERS[k].name, s->par[k]);
    }
    if (s->par[P_FORCE] < 0.0)
        return signals_fail(s, "%s: parameter load_magnitude must be >= 0 N, got %.17g",
                            SIGNALS_NAME, s->par[P_FORCE]);
    if (s->par[P_RAMP] < 0.0)
        return signals_fail(s, "%s: parameter load_ramp_time must be >= 0 s, got %.17g",
                            SIGNALS_NAME, s->par[P_RAMP]);
    if (s->run_up && !(s->par[P_TR] > 0.0))
        return signals_fail(s, "%s: parameter run_up_time must be > 0 s with run_up, got "
                            "%.17g", SIGNALS_NAME, s->par[P_TR]);
    return fmi2OK;
}

/* -- FMI 2.0: common functions --------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Signals *s = (Signals *)c;
    size_t n;
    int k;
    if (s == NULL)
        return fmi2Error;
    s->logging_on = loggingOn ? 1 : 0;
    if (nCategories == 0) {
        for (k = 0; k < N_CAT; k++)
            s->category_on[k] = s->logging_on;
        return fmi2OK;
    }
    if (categories == NULL)
        return signals_refuse(s, "fmi2SetDebugLogging with categories NULL");
    for (n = 0; n < nCategories; n++) {
        int found = 0;
        for (k = 0; k < N_CAT; k++) {
            if (categories[n] != NULL && strcmp(categories[n], CATEGORIES[k]) == 0) {
                s->category_on[k] = s->logging_on;
                found = 1;
            }
        }
        if (!found)
            return signals_refuse(s, "fmi2SetDebugLogging with an unknown log category "
                                  "(the categories are logStatusError, logEvents)");
    }
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    Signals *s;
    const char *name = (instanceName != NULL) ? instanceName : "";
    size_t length;
    int host_memory, k;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL)
        return NULL;
    if (fmuType != fmi2CoSimulation || fmuGUID == NULL ||
        strcmp(fmuGUID, SIGNALS_GUID) != 0 || name[0] == '\0') {
        if (functions->logger != NULL) {
            const char *why = fmuType != fmi2CoSimulation
                ? "OperationSignals: only co-simulation (fmi2CoSimulation) is supported"
                : (name[0] == '\0' ? "OperationSignals: an instance name is required"
                                   : "OperationSignals: wrong GUID; expected " SIGNALS_GUID);
            functions->logger(functions->componentEnvironment, name, fmi2Error,
                              "logStatusError", "%s", why);
        }
        return NULL;
    }
    length = strlen(name) + 1;
    host_memory = functions->allocateMemory != NULL && functions->freeMemory != NULL;
    s = (Signals *)(host_memory ? functions->allocateMemory(1, sizeof(Signals))
                                : calloc(1, sizeof(Signals)));
    if (s == NULL)
        return NULL;
    memset(s, 0, sizeof(Signals));
    s->callbacks = *functions;
    s->host_memory = host_memory;
    s->instance_name = (char *)(host_memory ? functions->allocateMemory(length, 1)
                                            : calloc(length, 1));
    if (s->instance_name == NULL) {
        if (host_memory)
            functions->freeMemory(s);
        else
            free(s);
        return NULL;
    }
    memcpy(s->instance_name, name, length);
    s->logging_on = loggingOn ? 1 : 0;
    for (k = 0; k < N_CAT; k++)
        s->category_on[k] = s->logging_on;
    signals_defaults(s);
    signals_info(s, "%s: instantiated", SIGNALS_NAME);
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    Signals *s = (Signals *)c;
    if (s == NULL)
        return;
    if (s->host_memory) {
        fmi2CallbackFreeMemory release = s->callbacks.freeMemory;
        release(s->instance_name);
        release(s);
    } else {
        free(s->instance_name);
        free(s);
    }
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Signals *s = (Signals *)c;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (s == NULL)
        return fmi2Error;
    if (s->mode != ST_INSTANTIATED)
        return wrong_mode(s, "fmi2SetupExperiment");
    if (!isfinite(startTime))
        return signals_fail(s, "%s: start time must be finite, got %g", SIGNALS_NAME,
                            startTime);
    s->t0 = startTime;
    s->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Signals *s = (Signals *)c;
    if (s == NULL)
        return fmi2Error;
    if (s->mode != ST_INSTANTIATED)
        return wrong_mode(s, "fmi2EnterInitializationMode");
    s->mode = ST_INITIALISATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Signals *s = (Signals *)c;
    if (s == NULL)
        return fmi2Error;
    if (s->mode != ST_INITIALISATION)
        return wrong_mode(s, "fmi2ExitInitializationMode");
    if (signals_configure(s) != fmi2OK)
        return fmi2Error;
    s->time = s->t0;
    evaluate(s, s->t0);
    s->mode = ST_STEPPING;
    signals_info(s, "%s: initialised at t0 = %g s", SIGNALS_NAME, s->t0);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Signals *s = (Signals *)c;
    if (s == NULL)
        return fmi2Error;
    if (s->mode != ST_STEPPING && s->mode != ST_INITIALISATION)
        return wrong_mode(s, "fmi2Terminate");
    s->mode = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Signals *s = (Signals *)c;
    if (s == NULL)
        return fmi2Error;
    signals_defaults(s);
    signals_info(s, "%s: reset", SIGNALS_NAME);
    return fmi2OK;
}

/* -- FMI 2.0: variables ---------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Signals *s = (Signals *)c;
    size_t n;
    if (s == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return signals_fail(s, "%s: fmi2GetReal with a NULL array", SIGNALS_NAME);
    /* before the first step the outputs are the signals at t0 with the present
     * parameters (a host may read them in initialisation mode) */
    if (s->mode == ST_INSTANTIATED || s->mode == ST_INITIALISATION)
        evaluate(s, s->t0);
    for (n = 0; n < nvr; n++) {
        const int k = real_parameter_index(vr[n]);
        if (vr[n] < N_OUT)
            value[n] = s->out[vr[n]];
        else if (k >= 0)
            value[n] = s->par[k];
        else
            return signals_fail(s, "%s: fmi2GetReal: no Real variable has value reference "
                                "%u", SIGNALS_NAME, vr[n]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Signals *s = (Signals *)c;
    size_t n;
    if (s == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (s->mode == ST_ERROR || s->mode == ST_TERMINATED)
        return wrong_mode(s, "fmi2SetReal");
    if (vr == NULL || value == NULL)
        return signals_fail(s, "%s: fmi2SetReal with a NULL array", SIGNALS_NAME);
    for (n = 0; n < nvr; n++) {
        const int k = real_parameter_index(vr[n]);
        if (vr[n] < N_OUT)
            return signals_fail(s, "%s: output %s cannot be set", SIGNALS_NAME,
                                OUTPUT_NAMES[vr[n]]);
        if (k < 0)
            return signals_fail(s, "%s: fmi2SetReal: no Real variable has value reference "
                                "%u", SIGNALS_NAME, vr[n]);
        if (s->mode != ST_INSTANTIATED && s->mode != ST_INITIALISATION)
            return signals_fail(s, "%s: parameter %s is fixed; set it before "
                                "fmi2ExitInitializationMode", SIGNALS_NAME,
                                REAL_PARAMETERS[k].name);
    }
    for (n = 0; n < nvr; n++)
        s->par[real_parameter_index(vr[n])] = value[n];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    Signals *s = (Signals *)c;
    size_t n;
    if (s == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (vr == NULL || value == NULL)
        return signals_fail(s, "%s: fmi2GetBoolean with a NULL array", SIGNALS_NAME);
    for (n = 0; n < nvr; n++) {
        if (vr[n] != VR_RUN_UP)
            return signals_fail(s, "%s: fmi2GetBoolean: no Boolean variable has value "
                                "reference %u", SIGNALS_NAME, vr[n]);
        value[n] = s->run_up ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    Signals *s = (Signals *)c;
    size_t n;
    if (s == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (s->mode == ST_ERROR || s->mode == ST_TERMINATED)
        return wrong_mode(s, "fmi2SetBoolean");
    if (vr == NULL || value == NULL)
        return signals_fail(s, "%s: fmi2SetBoolean with a NULL array", SIGNALS_NAME);
    for (n = 0; n < nvr; n++) {
        if (vr[n] != VR_RUN_UP)
            return signals_fail(s, "%s: fmi2SetBoolean: no Boolean variable has value "
                                "reference %u", SIGNALS_NAME, vr[n]);
        if (s->mode != ST_INSTANTIATED && s->mode != ST_INITIALISATION)
            return signals_fail(s, "%s: parameter run_up is fixed; set it before "
                                "fmi2ExitInitializationMode", SIGNALS_NAME);
    }
    for (n = 0; n < nvr; n++)
        s->run_up = value[n] ? 1 : 0;
    return fmi2OK;
}

/* No Integer or String variable: an empty call is fine, any value reference refused. */
static fmi2Status no_variables(Signals *s, const char *function, const char *type,
                               size_t nvr, const fmi2ValueReference vr[]) {
    if (s == NULL)
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    return signals_fail(s, "%s: %s: no %s variable has value reference %u", SIGNALS_NAME,
                        function, type, vr != NULL ? vr[0] : 0u);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)value;
    return no_variables((Signals *)c, "fmi2GetInteger", "Integer", nvr, vr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)value;
    return no_variables((Signals *)c, "fmi2GetString", "String", nvr, vr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)value;
    return no_variables((Signals *)c, "fmi2SetInteger", "Integer", nvr, vr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    return no_variables((Signals *)c, "fmi2SetString", "String", nvr, vr);
}

/* -- FMI 2.0: optional capabilities this FMU does not have ----------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return signals_refuse((Signals *)c, "fmi2GetFMUstate (canGetAndSetFMUstate is false)");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    (void)FMUstate;
    return signals_refuse((Signals *)c, "fmi2SetFMUstate (canGetAndSetFMUstate is false)");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return signals_refuse((Signals *)c, "fmi2FreeFMUstate (canGetAndSetFMUstate is false)");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    (void)size;
    return signals_refuse((Signals *)c, "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size) {
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return signals_refuse((Signals *)c, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate) {
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return signals_refuse((Signals *)c, "fmi2DeSerializeFMUstate");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return signals_refuse((Signals *)c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    return signals_refuse((Signals *)c, "fmi2SetRealInputDerivatives (no inputs)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    if (nvr == 0)
        return fmi2OK;
    return signals_refuse((Signals *)c, "fmi2GetRealOutputDerivatives "
                          "(maxOutputDerivativeOrder is 0)");
}

/* -- FMI 2.0: co-simulation ------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Signals *s = (Signals *)c;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (s == NULL)
        return fmi2Error;
    if (s->mode != ST_STEPPING)
        return wrong_mode(s, "fmi2DoStep");
    if (!isfinite(h) || !(h > 0.0))
        return signals_fail(s, "%s: fmi2DoStep: communication step size must be finite and "
                            "> 0, got %g at t = %.17g s", SIGNALS_NAME, h, t);
    if (!isfinite(t))
        return signals_fail(s, "%s: fmi2DoStep: communication point must be finite, got %g",
                            SIGNALS_NAME, t);
    s->time = step_end(s->t0, t, h);
    evaluate(s, s->time);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return signals_refuse((Signals *)c, "fmi2CancelStep (fmi2DoStep never returns "
                          "fmi2Pending)");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *value) {
    (void)k;
    (void)value;
    return c == NULL ? fmi2Error : fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *value) {
    Signals *s = (Signals *)c;
    if (s == NULL || value == NULL)
        return fmi2Error;
    if (k == fmi2LastSuccessfulTime) {
        *value = s->time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *value) {
    (void)k;
    (void)value;
    return c == NULL ? fmi2Error : fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *value) {
    Signals *s = (Signals *)c;
    if (s == NULL || value == NULL)
        return fmi2Error;
    if (k == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *value) {
    (void)k;
    (void)value;
    return c == NULL ? fmi2Error : fmi2Discard;
}
