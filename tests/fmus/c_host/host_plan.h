/*
 * The C host's plan (see fmi2_cosim_host.c for its items): the units it names, their
 * FMUs' libraries, the Gauss-Seidel order and the operation signals; reading it, and
 * the one place where an FMI call's status is checked.
 */
#ifndef HOST_PLAN_H
#define HOST_PLAN_H

#include <stdio.h>

#include "fmi2Functions.h"

#define MAX_UNITS 16
#define MAX_LIBS 16
#define MAX_VARS 256
#define MAX_SIGNALS 16
#define LINE 8192

typedef struct {
    char dir[LINE], id[256];
    void *handle;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2SetStringTYPE *set_string;
    fmi2DoStepTYPE *do_step;
} Library;

typedef struct {
    char name[256], guid[256];
    Library *lib;
    fmi2Component c;
    fmi2ValueReference in_vr[MAX_VARS], out_vr[MAX_VARS];
    int in_src[MAX_VARS], in_index[MAX_VARS];
    double in_val[MAX_VARS], out_val[MAX_VARS];
    int n_in, n_out;
} Unit;

/* The plan's settings (the units, inputs, outputs and order live in the globals). */
typedef struct {
    double h, t0, deadline_s, spin_s;
    long steps, setup_steps;
    int logging, realtime, priority;
    char step_log[LINE];
} Settings;

extern Library libs[MAX_LIBS];
extern int n_libs;
extern Unit units[MAX_UNITS];
extern int n_units;
extern int order[MAX_UNITS], n_order;
extern double *all_signals; /* steps x MAX_SIGNALS, read before the run */
extern const double *signals; /* the current step's row */
extern int n_signals;

/* One line "fmi2_cosim_host: ..." on stderr, exit 1. */
void die(const char *format, ...);
/* die naming the unit and the function when status is worse than fmi2Warning. */
void check(fmi2Status status, const Unit *u, const char *function);
Unit *unit_at(int k);
/* First pass over PLAN: settings, units (loading their FMUs), inputs, outputs, order. */
Settings read_plan(FILE *plan);
/* Set unit k's param and sparam lines of PLAN. */
void set_parameters(FILE *plan, int k);
/* Every line of SIGNALS (steps of them, the same number of values each). */
void read_signals(const char *path, long steps);
/* Every input names an existing source and output. */
void check_inputs(void);

#endif
