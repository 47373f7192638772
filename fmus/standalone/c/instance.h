/*
 * An instance of a standalone FMU, shared by the files of its FMI layer
 * (fmi2_standalone.c: life cycle; configuration.c: configuration, parameters, buffers and
 * entry calls; fmi2_variables.c: the variables and the rest of the interface).
 */
#ifndef MSDS_INSTANCE_H
#define MSDS_INSTANCE_H
#include "fmi2Functions.h"
#include "model_data.h"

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

/* the phases a call is allowed in */
#define IN_INSTANTIATED 1
#define IN_INIT 2
#define IN_STEPPING 4
#define IN_TERMINATED 8
#define IN_FAILED 16

/* one line to the host's logger (errors always, the rest when logging is on) */
void instance_log(const Instance *in, fmi2Status status, const char *format, ...);
/* the instance has failed: one logged line, fmi2Error */
fmi2Status instance_fail(Instance *in, const char *format, ...);
/* fmi2OK if the instance is in one of the phases of the mask, else one logged line */
fmi2Status instance_require(Instance *in, int allowed, const char *function);
char *copy_text(const char *s);

/* configuration.c */
const Configuration *select_configuration(Instance *in);
int check_parameters(Instance *in, const Configuration *k);
int prepare_buffers(Instance *in, const Configuration *k);
void free_buffers(Instance *in);
void set_role(Instance *in, int role, double value);
fmi2Status call_entry(Instance *in, int which, const char *function);
#endif
