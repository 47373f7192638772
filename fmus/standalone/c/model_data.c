/*
 * Reader of a standalone FMU's model data (the format: fmus/standalone/model_data.py).
 * Every length and index is checked against the file: a truncated or corrupted file is
 * refused with one line naming what is wrong, never read past its end.
 */
#include "model_data.h"
#include "numba_runtime.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char MAGIC[8] = {'M', 'S', 'D', 'S', 'F', 'M', 'U', '1'};

typedef struct {
    const uint8_t *at, *end;
    const char *failed; /* what could not be read */
} Cursor;

static int take(Cursor *c, void *out, size_t n, const char *what) {
    if (c->failed) return -1;
    if ((size_t)(c->end - c->at) < n) {
        c->failed = what;
        return -1;
    }
    if (out) memcpy(out, c->at, n);
    c->at += n;
    return 0;
}

static uint32_t u32(Cursor *c, const char *what) {
    uint32_t v = 0;
    take(c, &v, 4, what);
    return v;
}

static char *text(Cursor *c, const char *what) {
    uint32_t n = u32(c, what);
    if (c->failed || (size_t)(c->end - c->at) < n) {
        if (!c->failed) c->failed = what;
        return NULL;
    }
    char *s = malloc((size_t)n + 1);
    if (!s) {
        c->failed = "memory";
        return NULL;
    }
    memcpy(s, c->at, n);
    s[n] = '\0';
    c->at += n;
    return s;
}

static void typed_value(Cursor *c, uint8_t type, double *real, int64_t *integer, char **string,
                        const char *what) {
    if (type == VAR_REAL) take(c, real, 8, what);
    else if (type == VAR_STRING) *string = text(c, what);
    else take(c, integer, 8, what);
}

static int read_entry(Cursor *c, Entry *e, uint32_t n_buffers) {
    take(c, &e->kernel, 4, "entry kernel");
    e->n_args = u32(c, "entry argument count");
    if (c->failed) return -1;
    if ((int64_t)e->kernel >= (int64_t)msds_entry_count || e->kernel < -1) {
        c->failed = "entry kernel index";
        return -1;
    }
    if (e->n_args > 64) {
        c->failed = "entry argument count";
        return -1;
    }
    e->args = calloc(e->n_args ? e->n_args : 1, sizeof *e->args);
    for (uint32_t j = 0; j < e->n_args && !c->failed; j++) {
        e->args[j] = u32(c, "entry argument");
        if (ARG_BUFFER(e->args[j]) >= n_buffers) c->failed = "entry argument buffer index";
    }
    e->n_status = u32(c, "status count");
    if (c->failed || e->n_status > 64) {
        if (!c->failed) c->failed = "status count";
        return -1;
    }
    e->status = calloc(e->n_status ? e->n_status : 1, sizeof *e->status);
    for (uint32_t j = 0; j < e->n_status && !c->failed; j++) {
        take(c, &e->status[j].code, 8, "status code");
        e->status[j].text = text(c, "status text");
    }
    return c->failed ? -1 : 0;
}

static int read_buffer(Cursor *c, Buffer *b) {
    take(c, &b->dtype, 1, "buffer dtype");
    take(c, &b->role, 1, "buffer role");
    take(c, &b->ndim, 1, "buffer dimensions");
    take(c, NULL, 1, "buffer padding");
    b->source_vr = u32(c, "buffer source");
    if (c->failed) return -1;
    if (b->dtype > DTYPE_BOOL || b->role > ROLE_VARIABLE || b->ndim < 1 || b->ndim > 4) {
        c->failed = "buffer header";
        return -1;
    }
    b->count = 1;
    for (int d = 0; d < b->ndim; d++) {
        take(c, &b->dims[d], 8, "buffer shape");
        if (c->failed || b->dims[d] < 0 || b->dims[d] > (1 << 24)) {
            if (!c->failed) c->failed = "buffer shape";
            return -1;
        }
        b->count *= (size_t)b->dims[d];
    }
    b->bytes = b->count * (b->dtype == DTYPE_BOOL ? 1 : 8);
    if (b->role == ROLE_DATA) {
        b->data = c->at;
        take(c, NULL, b->bytes, "buffer data");
    }
    return c->failed ? -1 : 0;
}

static int read_configuration(Cursor *c, const ModelData *m, Configuration *k) {
    k->label = text(c, "configuration label");
    k->n_keys = u32(c, "key count");
    if (c->failed || k->n_keys > m->n_vars) {
        if (!c->failed) c->failed = "key count";
        return -1;
    }
    k->keys = calloc(k->n_keys ? k->n_keys : 1, sizeof *k->keys);
    for (uint32_t j = 0; j < k->n_keys && !c->failed; j++) {
        k->keys[j].vr = u32(c, "key variable");
        if (k->keys[j].vr >= m->n_vars) {
            c->failed = "key variable";
            break;
        }
        typed_value(c, m->vars[k->keys[j].vr].type, &k->keys[j].real, &k->keys[j].integer,
                    &k->keys[j].string, "key value");
    }
    k->fixed_step = u32(c, "fixed step");
    k->n_calculated = u32(c, "calculated count");
    if (c->failed || k->n_calculated > m->n_vars) {
        if (!c->failed) c->failed = "calculated count";
        return -1;
    }
    k->calculated_vr = calloc(k->n_calculated ? k->n_calculated : 1, sizeof *k->calculated_vr);
    k->calculated = calloc(k->n_calculated ? k->n_calculated : 1, sizeof *k->calculated);
    for (uint32_t j = 0; j < k->n_calculated && !c->failed; j++) {
        k->calculated_vr[j] = u32(c, "calculated variable");
        if (k->calculated_vr[j] >= m->n_vars) c->failed = "calculated variable";
        take(c, &k->calculated[j], 8, "calculated value");
    }
    k->n_buffers = u32(c, "buffer count");
    if (c->failed || k->n_buffers > 4096) {
        if (!c->failed) c->failed = "buffer count";
        return -1;
    }
    k->buffers = calloc(k->n_buffers ? k->n_buffers : 1, sizeof *k->buffers);
    for (uint32_t j = 0; j < k->n_buffers && !c->failed; j++) {
        if (read_buffer(c, &k->buffers[j]) != 0) return -1;
        const Buffer *b = &k->buffers[j];
        if ((b->role == ROLE_VARIABLE && b->source_vr >= m->n_vars) ||
            (b->role == ROLE_VALUES && (b->dtype != DTYPE_F64 || b->count != m->n_vars))) {
            c->failed = "buffer source";
            return -1;
        }
    }
    for (int e = 0; e < ENTRY_COUNT && !c->failed; e++)
        if (read_entry(c, &k->entries[e], k->n_buffers) != 0) return -1;
    return c->failed ? -1 : 0;
}

int model_data_read(const char *path, ModelData *m, char *error, size_t size) {
    memset(m, 0, sizeof *m);
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(error, size, "cannot open the model data %s", path);
        return -1;
    }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    m->image = n > 0 ? malloc((size_t)n) : NULL;
    if (!m->image || fread(m->image, 1, (size_t)n, f) != (size_t)n) {
        fclose(f);
        snprintf(error, size, "cannot read the model data %s", path);
        model_data_free(m);
        return -1;
    }
    fclose(f);
    m->size = (size_t)n;
    Cursor c = {m->image, m->image + m->size, NULL};
    char magic[8];
    uint32_t version = 0;
    if (take(&c, magic, 8, "header") != 0 || memcmp(magic, MAGIC, 8) != 0 ||
        take(&c, &version, 4, "version") != 0 || version != 1) {
        snprintf(error, size, "the model data %s is not an MSDS model data file of version 1",
                 path);
        model_data_free(m);
        return -1;
    }
    m->guid = text(&c, "guid");
    m->model_identifier = text(&c, "model identifier");
    m->n_vars = u32(&c, "variable count");
    if (!c.failed && m->n_vars > 100000) c.failed = "variable count";
    if (!c.failed) m->vars = calloc(m->n_vars ? m->n_vars : 1, sizeof *m->vars);
    for (uint32_t j = 0; j < m->n_vars && !c.failed; j++) {
        Variable *v = &m->vars[j];
        take(&c, &v->type, 1, "variable type");
        take(&c, &v->causality, 1, "variable causality");
        take(&c, &v->variability, 1, "variable variability");
        take(&c, NULL, 1, "variable padding");
        if (!c.failed && v->type > VAR_STRING) c.failed = "variable type";
        v->name = text(&c, "variable name");
        typed_value(&c, v->type, &v->real, &v->integer, &v->string, "variable start");
    }
    m->n_configs = u32(&c, "configuration count");
    if (!c.failed && (m->n_configs == 0 || m->n_configs > 256)) c.failed = "configuration count";
    if (!c.failed) m->configs = calloc(m->n_configs, sizeof *m->configs);
    for (uint32_t j = 0; j < m->n_configs && !c.failed; j++)
        read_configuration(&c, m, &m->configs[j]);
    if (!c.failed && c.at != c.end) c.failed = "trailing bytes";
    if (c.failed) {
        snprintf(error, size, "the model data %s is corrupted (at its %s)", path, c.failed);
        model_data_free(m);
        return -1;
    }
    return 0;
}

void model_data_free(ModelData *m) {
    for (uint32_t j = 0; m->vars && j < m->n_vars; j++) {
        free(m->vars[j].name);
        free(m->vars[j].string);
    }
    for (uint32_t j = 0; m->configs && j < m->n_configs; j++) {
        Configuration *k = &m->configs[j];
        free(k->label);
        for (uint32_t i = 0; k->keys && i < k->n_keys; i++) free(k->keys[i].string);
        free(k->keys);
        free(k->calculated_vr);
        free(k->calculated);
        free(k->buffers);
        for (int e = 0; e < ENTRY_COUNT; e++) {
            for (uint32_t i = 0; k->entries[e].status && i < k->entries[e].n_status; i++)
                free(k->entries[e].status[i].text);
            free(k->entries[e].status);
            free(k->entries[e].args);
        }
    }
    free(m->configs);
    free(m->vars);
    free(m->guid);
    free(m->model_identifier);
    free(m->image);
    memset(m, 0, sizeof *m);
}
