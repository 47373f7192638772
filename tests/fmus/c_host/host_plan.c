/*
 * The C host's plan: see host_plan.h.
 */
#ifdef _WIN32
#define __USE_MINGW_ANSI_STDIO 1 /* a correctly rounded strtod */
#endif
#include "host_plan.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "host_platform.h"

Library libs[MAX_LIBS];
int n_libs;
Unit units[MAX_UNITS];
int n_units;
int order[MAX_UNITS], n_order;
double *all_signals; /* steps x MAX_SIGNALS, read before the run */
const double *signals; /* the current step's row */
int n_signals;

void die(const char *format, ...) {
    va_list args;
    va_start(args, format);
    fprintf(stderr, "fmi2_cosim_host: ");
    vfprintf(stderr, format, args);
    fprintf(stderr, "\n");
    va_end(args);
    exit(1);
}

void check(fmi2Status status, const Unit *u, const char *function) {
    if (status > fmi2Warning) die("unit %s: %s returned status %d", u->name, function, status);
}

static void *symbol(Library *lib, const char *name) {
    void *f = platform_symbol(lib->handle, name);
    if (f == NULL) die("%s: no symbol %s", lib->id, name);
    return f;
}

static Library *library(const char *dir, const char *id) {
    for (int k = 0; k < n_libs; k++)
        if (strcmp(libs[k].dir, dir) == 0 && strcmp(libs[k].id, id) == 0) return &libs[k];
    if (n_libs == MAX_LIBS) die("too many FMUs");
    Library *lib = &libs[n_libs++];
    snprintf(lib->dir, sizeof lib->dir, "%s", dir);
    snprintf(lib->id, sizeof lib->id, "%s", id);
    char path[LINE + 300], error[1024] = "";
    platform_binary_path(dir, id, path, sizeof path);
    lib->handle = platform_load(path, error, sizeof error);
    if (lib->handle == NULL) die("cannot load %s: %s", path, error);
    lib->instantiate = (fmi2InstantiateTYPE *)symbol(lib, "fmi2Instantiate");
    lib->free_instance = (fmi2FreeInstanceTYPE *)symbol(lib, "fmi2FreeInstance");
    lib->setup = (fmi2SetupExperimentTYPE *)symbol(lib, "fmi2SetupExperiment");
    lib->enter_init =
        (fmi2EnterInitializationModeTYPE *)symbol(lib, "fmi2EnterInitializationMode");
    lib->exit_init = (fmi2ExitInitializationModeTYPE *)symbol(lib, "fmi2ExitInitializationMode");
    lib->terminate = (fmi2TerminateTYPE *)symbol(lib, "fmi2Terminate");
    lib->set_real = (fmi2SetRealTYPE *)symbol(lib, "fmi2SetReal");
    lib->get_real = (fmi2GetRealTYPE *)symbol(lib, "fmi2GetReal");
    lib->set_integer = (fmi2SetIntegerTYPE *)symbol(lib, "fmi2SetInteger");
    lib->set_boolean = (fmi2SetBooleanTYPE *)symbol(lib, "fmi2SetBoolean");
    lib->set_string = (fmi2SetStringTYPE *)symbol(lib, "fmi2SetString");
    lib->do_step = (fmi2DoStepTYPE *)symbol(lib, "fmi2DoStep");
    return lib;
}
Unit *unit_at(int k) {
    if (k < 0 || k >= n_units) die("plan: no unit %d", k);
    return &units[k];
}

void read_signals(const char *path, long steps) {
    FILE *file = fopen(path, "r");
    if (file == NULL) die("cannot read %s", path);
    all_signals = calloc((size_t)steps * MAX_SIGNALS, sizeof(double));
    if (all_signals == NULL) die("%s: no memory for %ld steps of signals", path, steps);
    char line[LINE];
    for (long k = 0; k < steps; k++) {
        if (fgets(line, sizeof line, file) == NULL)
            die(k ? "%s: no signals for step %ld" : "%s: no signals for t0", path, k + 1);
        int n = 0;
        char *p = line, *end;
        for (double v = strtod(p, &end); end != p && n < MAX_SIGNALS; v = strtod(p, &end)) {
            all_signals[k * MAX_SIGNALS + n++] = v;
            p = end;
        }
        if (k == 0) n_signals = n;
        if (n == 0) die("%s: line %ld has no numbers", path, k + 1);
        if (n != n_signals)
            die("%s: line %ld has %d values, expected %d", path, k + 1, n, n_signals);
    }
    fclose(file);
    signals = all_signals;
}


static double number(const char *text, const char *item, const char *line) {
    char *end;
    double v = strtod(text, &end);
    if (end == text || !isfinite(v)) die("plan: %s needs a number, got: %s", item, line);
    return v;
}

static long integer(const char *text, const char *item, const char *line) {
    char *end;
    long v = strtol(text, &end, 10);
    if (end == text) die("plan: %s needs an integer, got: %s", item, line);
    return v;
}

Settings read_plan(FILE *plan) {
    Settings s = {0.0, 0.0, -1.0, 300e-6, 0, 1, 0, 0, 0, ""};
    char line[LINE];
    while (fgets(line, sizeof line, plan)) {
        line[strcspn(line, "\r\n")] = '\0';
        char word[32] = "";
        int used = 0;
        if (sscanf(line, "%31s %n", word, &used) < 1 || word[0] == '#') continue;
        char *rest = line + used;
        if (strcmp(word, "step") == 0) {
            s.h = number(rest, word, line);
        } else if (strcmp(word, "steps") == 0) {
            s.steps = integer(rest, word, line);
        } else if (strcmp(word, "start") == 0) {
            s.t0 = number(rest, word, line);
        } else if (strcmp(word, "logging") == 0) {
            s.logging = (int)integer(rest, word, line);
        } else if (strcmp(word, "realtime") == 0) {
            s.realtime = (int)integer(rest, word, line);
        } else if (strcmp(word, "deadline_s") == 0) {
            s.deadline_s = number(rest, word, line);
            if (s.deadline_s <= 0.0) die("plan: deadline_s must be > 0, got: %s", line);
        } else if (strcmp(word, "spin_s") == 0) {
            s.spin_s = number(rest, word, line);
            if (s.spin_s < 0.0) die("plan: spin_s must be >= 0, got: %s", line);
        } else if (strcmp(word, "setup_steps") == 0) {
            s.setup_steps = integer(rest, word, line);
            if (s.setup_steps < 0) die("plan: setup_steps must be >= 0, got: %s", line);
        } else if (strcmp(word, "priority") == 0) {
            s.priority = (int)integer(rest, word, line);
            if (s.priority < 0 || s.priority > 99) die("plan: priority must be 0 ... 99");
        } else if (strcmp(word, "step_log") == 0) {
            if (*rest == '\0') die("plan: step_log needs a path, got: %s", line);
            snprintf(s.step_log, sizeof s.step_log, "%s", rest);
        } else if (strcmp(word, "unit") == 0) {
            if (n_units == MAX_UNITS) die("too many units");
            Unit *u = &units[n_units];
            char dir[LINE], id[256];
            if (sscanf(rest, "%255s %8191s %255s %255s", u->name, dir, id, u->guid) != 4)
                die("plan: bad unit line: %s", line);
            u->lib = library(dir, id);
            n_units++;
        } else if (strcmp(word, "input") == 0) {
            int k, src, index;
            unsigned vr;
            if (sscanf(rest, "%d %u %d %d", &k, &vr, &src, &index) != 4)
                die("plan: bad input line: %s", line);
            Unit *u = unit_at(k);
            if (u->n_in == MAX_VARS) die("too many inputs");
            u->in_vr[u->n_in] = vr;
            u->in_src[u->n_in] = src;
            u->in_index[u->n_in++] = index;
        } else if (strcmp(word, "output") == 0) {
            int k;
            unsigned vr;
            if (sscanf(rest, "%d %u", &k, &vr) != 2) die("plan: bad output line: %s", line);
            Unit *u = unit_at(k);
            if (u->n_out == MAX_VARS) die("too many outputs");
            u->out_vr[u->n_out++] = vr;
        } else if (strcmp(word, "order") == 0) {
            char *p = rest, *end;
            for (long k = strtol(p, &end, 10); end != p; k = strtol(p, &end, 10)) {
                if (n_order == MAX_UNITS) die("plan: order names too many units: %s", line);
                order[n_order++] = (int)k;
                p = end;
            }
        } else if (strcmp(word, "param") != 0 && strcmp(word, "sparam") != 0) {
            die("plan: unknown item %s in: %s", word, line);
        }
    }
    if (s.h <= 0.0 || s.steps <= 0 || n_units == 0 || n_order != n_units)
        die("plan: step, steps, units and an order naming every unit are required");
    if (s.realtime != 0 && s.realtime != 1) die("plan: realtime must be 0 or 1");
    if (s.deadline_s < 0.0) s.deadline_s = s.h;
    for (int k = 0; k < n_order; k++) unit_at(order[k]);
    return s;
}

void set_parameters(FILE *plan, int k) {
    Unit *u = &units[k];
    char line[LINE];
    rewind(plan);
    while (fgets(line, sizeof line, plan)) {
        line[strcspn(line, "\r\n")] = '\0';
        int unit, used = 0;
        unsigned vr;
        char type;
        if (sscanf(line, "param %d %c %u %n", &unit, &type, &vr, &used) == 3 && used &&
            unit == k) {
            const char *value = line + used;
            if (type == 'R') {
                fmi2Real v = number(value, "param", line);
                check(u->lib->set_real(u->c, &vr, 1, &v), u, "fmi2SetReal");
            } else if (type == 'I') {
                fmi2Integer v = (fmi2Integer)integer(value, "param", line);
                check(u->lib->set_integer(u->c, &vr, 1, &v), u, "fmi2SetInteger");
            } else if (type == 'B') {
                fmi2Boolean v = integer(value, "param", line) ? fmi2True : fmi2False;
                check(u->lib->set_boolean(u->c, &vr, 1, &v), u, "fmi2SetBoolean");
            } else {
                die("plan: bad parameter type in: %s", line);
            }
        } else if (sscanf(line, "sparam %d %u %n", &unit, &vr, &used) == 2 && unit == k) {
            fmi2String v = line + used;
            check(u->lib->set_string(u->c, &vr, 1, &v), u, "fmi2SetString");
        }
    }
}

void check_inputs(void) {
    for (int k = 0; k < n_units; k++)
        for (int j = 0; j < units[k].n_in; j++) {
            int src = units[k].in_src[j], index = units[k].in_index[j];
            int n = src < 0 ? n_signals : unit_at(src)->n_out;
            if (index < 0 || index >= n)
                die("plan: input %d of unit %s reads output %d of %s, which has %d", j,
                    units[k].name, index, src < 0 ? "the signals" : units[src].name, n);
        }
}

