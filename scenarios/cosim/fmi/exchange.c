/* One macro step of the master's exchange over FMI 2.0 co-simulation FMUs, in C.
 *
 * What scenarios/cosim/master/co_simulation.py (CoSimulation._generic_step) does unit by unit through
 * fmpy, as one call: gather each unit's inputs from the bus, fmi2SetReal, fmi2DoStep,
 * fmi2GetReal of its outputs into the bus; Gauss-Seidel (each unit sees the outputs
 * of the units before it in the step) or Jacobi (every unit sees the outputs of the
 * previous step). A Gauss-Seidel step stops after a unit whose outputs are not finite
 * (a NaN goes no further than the unit that made it), as the Python loop does.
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
} msds_unit;

/* Which call failed (*failed_call): */
enum { MSDS_SET_REAL = 0, MSDS_DO_STEP = 1, MSDS_GET_REAL = 2 };

static int set_inputs(msds_unit *u, const double *bus) {
    for (size_t m = 0; m < u->n_in; m++) u->in_values[m] = bus[u->gather[m]];
    return u->n_in ? u->set_real(u->component, u->in_vr, u->n_in, u->in_values) : fmi2OK;
}

static int get_outputs(msds_unit *u) {
    return u->n_out ? u->get_real(u->component, u->out_vr, u->n_out, u->out_values) : fmi2OK;
}

/* Returns the worst status (fmi2OK or fmi2Warning: go on); above fmi2Warning the
 * exchange stopped at *failed_unit in *failed_call. */
int msds_exchange(msds_unit *units, int n_units, int jacobi, const double *bus, double t,
                  double h, int *failed_unit, int *failed_call) {
    int worst = fmi2OK, status;
#define MSDS_CHECK(call, unit, which)                                        \
    status = (call);                                                        \
    if (status > worst) worst = status;                                     \
    if (status > fmi2Warning) {                                             \
        *failed_unit = (unit);                                              \
        *failed_call = (which);                                             \
        return status;                                                      \
    }
    if (jacobi) {
        for (int j = 0; j < n_units; j++) { MSDS_CHECK(set_inputs(&units[j], bus), j, MSDS_SET_REAL) }
        for (int j = 0; j < n_units; j++) {
            MSDS_CHECK(units[j].do_step(units[j].component, t, h, fmi2True), j, MSDS_DO_STEP)
        }
        for (int j = 0; j < n_units; j++) { MSDS_CHECK(get_outputs(&units[j]), j, MSDS_GET_REAL) }
        return worst;
    }
    for (int j = 0; j < n_units; j++) {
        msds_unit *u = &units[j];
        MSDS_CHECK(set_inputs(u, bus), j, MSDS_SET_REAL)
        MSDS_CHECK(u->do_step(u->component, t, h, fmi2True), j, MSDS_DO_STEP)
        MSDS_CHECK(get_outputs(u), j, MSDS_GET_REAL)
        double square = 0.0;  /* the Python loop's test: the outputs' dot product */
        for (size_t m = 0; m < u->n_out; m++) square += u->out_values[m] * u->out_values[m];
        if (!isfinite(square)) break;
    }
#undef MSDS_CHECK
    return worst;
}
