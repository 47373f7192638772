/*
 * A small FMI 2.0 co-simulation host in C, for the tests: what a C/C++ tool does.
 *
 *   fmi2_cosim_host PLAN SIGNALS OUT.csv
 *
 * One source for linux64 (gcc), win64 (x86_64-w64-mingw32-gcc) and darwin64 (clang): the
 * plan and the units are host_plan.c, the platform layer host_platform.c, the timing and
 * pacing host_pacing.c; this file runs the co-simulation.
 *
 * PLAN (text, one item per line, written by tests/fmus/test_c_host.py):
 *   step H | steps N | start T0 | logging 0|1
 *   unit NAME DIR MODEL_IDENTIFIER GUID     (DIR = the extracted FMU; in the order the
 *                                            units are instantiated and set up)
 *   param UNIT R|I|B VR VALUE               (UNIT = index in the unit list)
 *   sparam UNIT VR TEXT...                  (a String parameter, rest of the line)
 *   input UNIT VR SOURCE INDEX              (SOURCE = unit index or -1 for the operation
 *                                            signals; INDEX into the source's outputs)
 *   output UNIT VR                          (the unit's outputs, in recording order)
 *   order U0 U1 ...                         (Gauss-Seidel order)
 *   realtime 0|1                            (pace the steps to the wall clock, default 0)
 *   deadline_s D | spin_s S | setup_steps M (pacing: a step is due D after its release,
 *                                            default H; spin S before a release, default
 *                                            300e-6; M unpaced set-up steps, default 1)
 *   priority P                              (1 ... 99: real-time scheduling while
 *                                            stepping, SCHED_FIFO P and locked memory on
 *                                            Linux, the time-critical class on Windows;
 *                                            refused: one line on stderr, run on)
 *   step_log PATH                           (write each step's computation and lateness,
 *                                            ns, to PATH: "k computation lateness")
 * SIGNALS: one line per step k = 0..N-1: the operation signals at t0 + k h.
 *
 * Each FMU is loaded once (DIR/binaries/<platform>/MODEL_IDENTIFIER.<so|dll|dylib>)
 * however many instances it has. The host instantiates every unit (resource location:
 * the file URI of DIR/resources, file:///C:/... on Windows), then per unit sets its
 * parameters, calls fmi2SetupExperiment and fmi2EnterInitializationMode; then, in ORDER,
 * sets each unit's inputs from the newest outputs, leaves initialisation mode and reads
 * its outputs; then steps Gauss-Seidel: per step, per unit in ORDER, set inputs,
 * fmi2DoStep(t0 + (k-1) h, h), get outputs. OUT.csv gets the time, the operation signals
 * and every unit's outputs at every communication point (%.17g, "\n" line ends on every
 * platform). stdout gets key=value lines: "instantiate ..." (ms until the last
 * fmi2Instantiate returned, from the process start as the OS records it, from main and
 * from the first fmi2Instantiate; "initialised_..." until the last
 * fmi2ExitInitializationMode returned, the host's reading of SIGNALS left out),
 * "step_time ..." (per-step computation percentiles, host_pacing.h) and, paced,
 * "realtime ..." (misses, computation and lateness percentiles). Any failing FMI call or
 * bad plan ends the host with exit 1 and one line naming the unit and the function, or
 * the plan item; success is exit 0 after freeing everything.
 */
#ifdef _WIN32
#define __USE_MINGW_ANSI_STDIO 1 /* C99 printf and a correctly rounded strtod */
#endif
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "host_pacing.h"
#include "host_plan.h"
#include "host_platform.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s %d %s] ", instance ? instance : "?", (int)status,
            category ? category : "");
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

static void set_inputs(Unit *u) {
    for (int j = 0; j < u->n_in; j++)
        u->in_val[j] = u->in_src[j] < 0 ? signals[u->in_index[j]]
                                        : unit_at(u->in_src[j])->out_val[u->in_index[j]];
    if (u->n_in) check(u->lib->set_real(u->c, u->in_vr, u->n_in, u->in_val), u, "fmi2SetReal");
}

static void get_outputs(Unit *u) {
    if (u->n_out)
        check(u->lib->get_real(u->c, u->out_vr, u->n_out, u->out_val), u, "fmi2GetReal");
}

/* The CSV's columns: the time, the signals, every unit's outputs in ORDER. */
static int n_columns(void) {
    int n = 1 + n_signals;
    for (int k = 0; k < n_order; k++) n += units[order[k]].n_out;
    return n;
}

/* The row at time t into row[0 .. n_columns()). */
static void fill_row(double *row, double t) {
    int n = 0;
    row[n++] = t;
    for (int j = 0; j < n_signals; j++) row[n++] = signals[j];
    for (int k = 0; k < n_order; k++) {
        const Unit *u = &units[order[k]];
        for (int j = 0; j < u->n_out; j++) row[n++] = u->out_val[j];
    }
}

static void write_row(FILE *out, const double *row, int n) {
    for (int j = 0; j < n; j++) fprintf(out, j ? ",%.17g" : "%.17g", row[j]);
    fprintf(out, "\n");
}

int main(int argc, char **argv) {
    platform_init();
    int64_t main_ns = platform_now_ns(), resolution_ns = 0;
    int64_t since_start_ns = platform_since_process_start_ns(&resolution_ns);
    if (argc != 4) die("usage: fmi2_cosim_host PLAN SIGNALS OUT.csv");
    FILE *plan = fopen(argv[1], "r");
    if (plan == NULL) die("cannot read %s", argv[1]);
    Settings s = read_plan(plan);

    int64_t first_ns = platform_now_ns();
    for (int k = 0; k < n_units; k++) { /* instantiate all, then set each up */
        Unit *u = &units[k];
        char uri[3 * LINE + 32];
        if (platform_resource_uri(u->lib->dir, uri, sizeof uri) != 0)
            die("unit %s: cannot make the resource URI of %s", u->name, u->lib->dir);
        u->c = u->lib->instantiate(u->name, fmi2CoSimulation, u->guid, uri, &CALLBACKS,
                                   fmi2False, s.logging ? fmi2True : fmi2False);
        if (u->c == NULL) die("unit %s: fmi2Instantiate returned NULL", u->name);
    }
    int64_t instantiated_ns = platform_now_ns();
    for (int k = 0; k < n_units; k++) {
        Unit *u = &units[k];
        set_parameters(plan, k);
        check(u->lib->setup(u->c, fmi2False, 0.0, s.t0, fmi2False, 0.0), u,
              "fmi2SetupExperiment");
        check(u->lib->enter_init(u->c), u, "fmi2EnterInitializationMode");
    }
    fclose(plan);
    int64_t entered_ns = platform_now_ns();
    read_signals(argv[2], s.steps); /* not part of the initialisation time */
    check_inputs();

    FILE *out = fopen(argv[3], "wb");
    if (out == NULL) die("cannot write %s", argv[3]);
    static char buffer[1 << 20]; /* few writes while stepping */
    setvbuf(out, buffer, _IOFBF, sizeof buffer);
    int64_t exit_ns = platform_now_ns();
    for (int k = 0; k < n_order; k++) { /* initialisation: one Gauss-Seidel pass */
        Unit *u = &units[order[k]];
        set_inputs(u);
        check(u->lib->exit_init(u->c), u, "fmi2ExitInitializationMode");
        get_outputs(u);
    }
    int64_t initialised_ns = entered_ns + (platform_now_ns() - exit_ns);
    double ms = 1e-6, start_ns = since_start_ns < 0 ? NAN : (double)(main_ns - since_start_ns);
    printf("instantiate units=%d libraries=%d from_process_start_ms=%.3f from_main_ms=%.3f "
           "from_first_instantiate_ms=%.3f initialised_from_process_start_ms=%.3f "
           "initialised_from_first_instantiate_ms=%.3f process_start_resolution_ms=%.4g "
           "platform=%s\n",
           n_units, n_libs, ((double)instantiated_ns - start_ns) * ms,
           (double)(instantiated_ns - main_ns) * ms, (double)(instantiated_ns - first_ns) * ms,
           ((double)initialised_ns - start_ns) * ms, (double)(initialised_ns - first_ns) * ms,
           (double)resolution_ns * ms, PLATFORM_FOLDER);
    /* paced, the rows are kept in memory and written after the run, as the Python
     * master records them; unpaced, each is written after its step */
    int columns = n_columns();
    size_t rows = s.realtime ? (size_t)s.steps + 1 : 1;
    if ((double)rows * columns * sizeof(double) > 1e9)
        die("plan: a paced run of %ld steps keeps %d columns in memory, over 1 GB", s.steps,
            columns);
    double *records = malloc(rows * (size_t)columns * sizeof(double));
    if (records == NULL) die("no memory for the records of %ld steps", s.steps);
    fill_row(records, s.t0);
    if (!s.realtime) write_row(out, records, columns);

    Pacer pacer;
    if (pacer_init(&pacer, s.realtime, s.h, s.deadline_s, s.spin_s, s.setup_steps, s.steps))
        die("no memory for the step records of %ld steps", s.steps);
    if (s.priority) { /* after the set-up, before the stepping */
        char error[256] = "";
        if (platform_realtime_priority(s.priority, error, sizeof error) != 0) {
            fprintf(stderr, "fmi2_cosim_host: priority %d refused, normal scheduling: %s\n",
                    s.priority, error);
            s.priority = 0;
        }
    }
    int64_t began = platform_now_ns();
    for (long k = 1; k <= s.steps; k++) {
        double t = s.t0 + (double)(k - 1) * s.h;
        signals = all_signals + (k - 1) * MAX_SIGNALS;
        pacer_before_step(&pacer, k);
        for (int j = 0; j < n_order; j++) {
            Unit *u = &units[order[j]];
            set_inputs(u);
            check(u->lib->do_step(u->c, t, s.h, fmi2True), u, "fmi2DoStep");
            get_outputs(u);
        }
        pacer_after_step(&pacer, k);
        if (s.realtime) {
            fill_row(records + (size_t)k * (size_t)columns, s.t0 + (double)k * s.h);
        } else {
            fill_row(records, s.t0 + (double)k * s.h);
            write_row(out, records, columns); /* after the step's end */
        }
    }
    double wall = (double)(platform_now_ns() - began) * 1e-9;
    printf("steps %ld, stepping wall time %.6f s, %.1f us per macro step (with the CSV)\n",
           s.steps, wall, 1e6 * wall / (double)s.steps);
    pacer_print_step_time(&pacer, stdout);
    if (s.realtime) {
        pacer_print_realtime(&pacer, s.priority, stdout);
        for (long k = 0; k <= s.steps; k++)
            write_row(out, records + (size_t)k * (size_t)columns, columns);
    }
    free(records);
    if (s.step_log[0] && pacer_write_log(&pacer, s.step_log) != 0)
        die("cannot write the step log %s", s.step_log);
    pacer_free(&pacer);
    if (fclose(out) != 0) die("cannot write %s", argv[3]);
    for (int k = 0; k < n_units; k++) {
        Unit *u = &units[k];
        check(u->lib->terminate(u->c), u, "fmi2Terminate");
        u->lib->free_instance(u->c);
    }
    for (int k = 0; k < n_libs; k++) platform_unload(libs[k].handle);
    free(all_signals);
    return 0;
}
