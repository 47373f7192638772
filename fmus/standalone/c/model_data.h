/*
 * The model data of a standalone FMU (resources/model_data.bin), as read by model_data.c.
 *
 * Written by fmus/standalone/model_data.py, which documents the format. The project's
 * Python computes everything at build time (the unit initialised in each configuration,
 * its kernels' argument buffers); the FMU's C layer only copies buffers and calls the
 * compiled entry kernels on them.
 */
#ifndef MSDS_MODEL_DATA_H
#define MSDS_MODEL_DATA_H
#include <stddef.h>
#include <stdint.h>

enum { VAR_REAL = 0, VAR_INTEGER = 1, VAR_BOOLEAN = 2, VAR_STRING = 3 };
enum { CAUSALITY_PARAMETER = 0, CAUSALITY_CALCULATED = 1, CAUSALITY_INPUT = 2,
       CAUSALITY_OUTPUT = 3, CAUSALITY_LOCAL = 4 };
enum { DTYPE_F64 = 0, DTYPE_I64 = 1, DTYPE_BOOL = 2 };
/* where a buffer's contents come from */
enum { ROLE_DATA = 0,       /* the shipped data, copied into every instance */
       ROLE_VALUES = 1,     /* the instance's Real values, index = value reference */
       ROLE_TIME = 2,       /* the communication point of fmi2DoStep (s) */
       ROLE_STEP = 3,       /* the communication step of fmi2DoStep (s) */
       ROLE_START_TIME = 4, /* tStart of fmi2SetupExperiment (s) */
       ROLE_VARIABLE = 5 }; /* the value of variable source_vr when initialisation ends */
enum { ENTRY_INIT = 0, ENTRY_START = 1, ENTRY_STEP = 2, ENTRY_COUNT = 3 };

typedef struct {
    uint8_t type, causality, variability;
    char *name;
    double real;       /* start, by type */
    int64_t integer;   /* Integer and Boolean */
    char *string;
} Variable;

typedef struct {
    uint32_t vr;
    double real;
    int64_t integer;
    char *string;
} Key;

typedef struct {
    uint8_t dtype, role, ndim;
    uint32_t source_vr;
    int64_t dims[4];
    size_t count;       /* elements */
    size_t bytes;
    const uint8_t *data; /* ROLE_DATA: into the file's image */
} Buffer;

typedef struct {
    int64_t code;
    char *text;
} StatusText;

/* an entry argument passed as a scalar (its buffer's one element), not as an array */
#define ARG_SCALAR 0x80000000u
#define ARG_BUFFER(a) ((a) & ~ARG_SCALAR)

typedef struct {
    int32_t kernel;     /* index into msds_entries, -1: none */
    uint32_t n_args;
    uint32_t *args;     /* buffer indices, | ARG_SCALAR for a scalar argument */
    uint32_t n_status;
    StatusText *status;
} Entry;

typedef struct {
    char *label;
    uint32_t n_keys;
    Key *keys;
    uint32_t fixed_step;
    uint32_t n_calculated;
    uint32_t *calculated_vr;
    double *calculated;
    uint32_t n_buffers;
    Buffer *buffers;
    Entry entries[ENTRY_COUNT];
} Configuration;

typedef struct {
    uint8_t *image;     /* the file's bytes (buffers point into it) */
    size_t size;
    char *guid, *model_identifier;
    uint32_t n_vars;
    Variable *vars;
    uint32_t n_configs;
    Configuration *configs;
} ModelData;

/* Read path into data; 0 on success, else -1 with a one-line reason in error. */
int model_data_read(const char *path, ModelData *data, char *error, size_t size);
void model_data_free(ModelData *data);
#endif
