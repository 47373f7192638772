/*
 * The configuration of a standalone FMU's instance: the one its parameters select, the
 * check that every other parameter is one the build can honour, the instance's copies of
 * the configuration's buffers and the calls of its entry kernels (the FMI layer's part
 * that knows the model data; fmi2_standalone.c).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"
#include "numba_runtime.h"

void free_buffers(Instance *in) {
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

const Configuration *select_configuration(Instance *in) {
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
        instance_fail(in, "fmi2ExitInitializationMode: parameter %s = %s: this standalone FMU was built "
             "for %s only", m->vars[vr].name, got, built);
        return NULL;
    }
    instance_fail(in, "fmi2ExitInitializationMode: no configuration of this FMU matches its parameters");
    return NULL;
}

static int honoured(const Configuration *k, uint32_t vr) {
    for (uint32_t i = 0; i < k->n_keys; i++)
        if (k->keys[i].vr == vr) return 1;
    for (uint32_t j = 0; j < k->n_buffers; j++)
        if (k->buffers[j].role == ROLE_VARIABLE && k->buffers[j].source_vr == vr) return 1;
    return 0;
}

int check_parameters(Instance *in, const Configuration *k) {
    for (uint32_t vr = 0; vr < in->data.n_vars; vr++) {
        const Variable *v = &in->data.vars[vr];
        if (v->causality != CAUSALITY_PARAMETER || honoured(k, vr)) continue;
        if (same_value(in, vr, v->real, v->integer, v->string)) continue;
        char got[512], built[512];
        value_text(in, vr, in->real[vr], in->integer[vr], in->string[vr], got, sizeof got);
        value_text(in, vr, v->real, v->integer, v->string, built, sizeof built);
        instance_fail(in, "fmi2ExitInitializationMode: parameter %s = %s cannot be honoured: this "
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

int prepare_buffers(Instance *in, const Configuration *k) {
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

void set_role(Instance *in, int role, double value) {
    for (uint32_t j = 0; j < in->config->n_buffers; j++)
        if (in->config->buffers[j].role == role) memcpy(in->buffers[j], &value, 8);
}

fmi2Status call_entry(Instance *in, int which, const char *function) {
    const Entry *e = &in->config->entries[which];
    if (e->kernel < 0) return fmi2OK;
    int64_t status = msds_entries[e->kernel](in->args[which], in->dims[which]);
    char message[256];
    if (msds_rt_take_error(message, sizeof message))
        return instance_fail(in, "%s at t = %.17g s: %s", function, in->time_s, message);
    if (status == 0) return fmi2OK;
    for (uint32_t j = 0; j < e->n_status; j++)
        if (e->status[j].code == status)
            return instance_fail(in, "%s at t = %.17g s: %s", function, in->time_s, e->status[j].text);
    return instance_fail(in, "%s at t = %.17g s: the kernel returned status %lld", function, in->time_s,
                (long long)status);
}

