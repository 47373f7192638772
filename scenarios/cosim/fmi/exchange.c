/* One macro step of the master's exchange over FMI 2.0 co-simulation FMUs, in C.
 *
 * What scenarios/cosim/master/co_simulation.py (CoSimulation._generic_step) does unit by
 * unit through fmpy, as one call: it walks the master's exchange schedule
 * (scenarios/cosim/master/exchange_schedule.py: rows (operation, unit), the one
 * definition of Gauss-Seidel and Jacobi) and maps each operation to FMI: gather the
 * unit's inputs from the bus and fmi2SetReal, fmi2DoStep, fmi2GetReal of its outputs
 * into the bus, or end the step if those outputs are not finite; an external
 * controller's current commands are clipped to the limit as they are read
 * (scenarios/cosim/master/command_limit.py, the same rule) and counted.
 * The FMUs' functions are the ones fmpy loaded (their addresses); the arrays are the
 * master's (the bus, the ports' value references and buffers). Built by
 * scenarios/cosim/fmi/exchange.py with gcc.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "fmi2Functions.h"

typedef struct {
    fmi2Component component;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    size_t n_in;
    const fmi2ValueReference *in_vr;
    const intptr_t *gather;    /* bus index of each input */
    double *in_values;         /* the input port's buffer (a view of the bus) */
    size_t n_out;
    const fmi2ValueReference *out_vr;
    double *out_values;        /* the output port's buffer (a view of the bus) */
    size_t n_clip;             /* outputs clipped to +-clip_limit (0: none) */
    const intptr_t *clip_at;   /* their positions in out_values */
    double clip_limit;         /* the current limit (A) */
    int64_t *clip_counts;      /* per clipped output: commands clipped so far */
    double *clip_largest;      /* per clipped output: the largest |command| (A) */
    double *clip_first_t;      /* the time of the first clip (s; NaN: none yet) */
} msds_unit;

/* The schedule's operations (exchange_schedule.py); *failed_call is one of the first
 * three. */
enum { MSDS_SET_INPUTS = 0, MSDS_DO_STEP = 1, MSDS_GET_OUTPUTS = 2, MSDS_STOP_IF_NOT_FINITE = 3 };

static int set_inputs(msds_unit *u, const double *bus) {
    for (size_t m = 0; m < u->n_in; m++) u->in_values[m] = bus[u->gather[m]];
    return u->n_in ? u->set_real(u->component, u->in_vr, u->n_in, u->in_values) : fmi2OK;
}

static int get_outputs(msds_unit *u) {
    return u->n_out ? u->get_real(u->component, u->out_vr, u->n_out, u->out_values) : fmi2OK;
}

/* A finite command beyond the limit is set to the limit with its sign; NaN and inf are
 * left for the supervision (the run ends diverged). */
static void clip_commands(msds_unit *u, double t) {
    for (size_t m = 0; m < u->n_clip; m++) {
        double *v = &u->out_values[u->clip_at[m]];
        double magnitude = fabs(*v);
        if (!isfinite(*v) || magnitude <= u->clip_limit) continue;
        if (isnan(*u->clip_first_t)) *u->clip_first_t = t;
        u->clip_counts[m] += 1;
        if (magnitude > u->clip_largest[m]) u->clip_largest[m] = magnitude;
        *v = copysign(u->clip_limit, *v);
    }
}

static int outputs_finite(const msds_unit *u) {
    double square = 0.0;  /* the Python loop's test: the outputs' dot product */
    for (size_t m = 0; m < u->n_out; m++) square += u->out_values[m] * u->out_values[m];
    return isfinite(square);
}

/* Walks the n_ops rows (operation, unit) of schedule. Returns the worst status
 * (fmi2OK or fmi2Warning: go on); above fmi2Warning the exchange stopped at
 * *failed_unit in *failed_call. Every FMI call's status is checked here, in one place. */
int msds_exchange(msds_unit *units, const int32_t *schedule, int n_ops, const double *bus,
                  double t, double h, int *failed_unit, int *failed_call) {
    int worst = fmi2OK;
    for (int k = 0; k < n_ops; k++) {
        int op = schedule[2 * k], j = schedule[2 * k + 1], status;
        msds_unit *u = &units[j];
        switch (op) {
        case MSDS_SET_INPUTS: status = set_inputs(u, bus); break;
        case MSDS_DO_STEP: status = u->do_step(u->component, t, h, fmi2True); break;
        case MSDS_GET_OUTPUTS: status = get_outputs(u); break;
        default:  /* MSDS_STOP_IF_NOT_FINITE */
            if (!outputs_finite(u)) return worst;
            continue;
        }
        if (status > worst) worst = status;
        if (status > fmi2Warning) {
            *failed_unit = j;
            *failed_call = op;
            return status;
        }
        if (op == MSDS_GET_OUTPUTS && u->n_clip) clip_commands(u, t + h);
    }
    return worst;
}
