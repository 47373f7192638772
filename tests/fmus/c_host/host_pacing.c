/*
 * Step timing and real-time pacing of the C host: see host_pacing.h.
 */
#ifdef _WIN32
#define __USE_MINGW_ANSI_STDIO 1 /* %lld */
#endif
#include "host_pacing.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "host_platform.h"

/* The quantiles reported, as scenarios.cosim.realtime.pacer.QUANTILES. */
static const char *const QUANTILE_NAMES[] = {"median", "p99", "p999", "max"};
static const double QUANTILES[] = {0.5, 0.99, 0.999, 1.0};
#define N_QUANTILES 4

int pacer_init(Pacer *pacer, int realtime, double step_s, double deadline_s, double spin_s,
               long setup_steps, long n_steps) {
    memset(pacer, 0, sizeof *pacer);
    pacer->realtime = realtime;
    pacer->h_ns = step_s * 1e9;
    pacer->deadline_ns = deadline_s * 1e9;
    pacer->spin_ns = (int64_t)(spin_s * 1e9);
    pacer->setup_steps = realtime ? setup_steps : 0;
    pacer->n_steps = n_steps;
    pacer->computation_ns = calloc((size_t)n_steps, sizeof(int64_t));
    pacer->lateness_ns = calloc((size_t)n_steps, sizeof(int64_t));
    return pacer->computation_ns && pacer->lateness_ns ? 0 : -1;
}

void pacer_before_step(Pacer *pacer, long k) {
    long j = k - pacer->setup_steps; /* the paced step's number */
    if (!pacer->realtime || j <= 0) {
        pacer->started = platform_now_ns();
        return;
    }
    if (!pacer->has_t0) {
        pacer->t0 = platform_now_ns();
        pacer->has_t0 = 1;
    }
    int64_t release = pacer->t0 + llround((double)(j - 1) * pacer->h_ns);
    if (release - platform_now_ns() > pacer->spin_ns)
        platform_sleep_until_ns(release - pacer->spin_ns);
    int64_t now = platform_now_ns();
    while (now < release) now = platform_now_ns();
    pacer->started = now;
}

void pacer_after_step(Pacer *pacer, long k) {
    int64_t end = platform_now_ns();
    long i = k - 1, j = k - pacer->setup_steps;
    if (i >= 0 && i < pacer->n_steps) {
        pacer->computation_ns[i] = end - pacer->started;
        pacer->steps = k;
    }
    pacer->end = end;
    if (!pacer->realtime) return;
    if (j <= 0) {
        pacer->has_t0 = j == 0; /* the set-up's end is T0 */
        pacer->t0 = end;
        return;
    }
    int64_t due = pacer->t0 + llround((double)(j - 1) * pacer->h_ns + pacer->deadline_ns);
    if (i < pacer->n_steps) pacer->lateness_ns[i] = end - due;
}

static int by_value(const void *a, const void *b) {
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The quantiles of values[0..n) in us, linear interpolation (numpy's default). */
static void quantiles_us(const int64_t *values, long n, double found[N_QUANTILES]) {
    for (int q = 0; q < N_QUANTILES; q++) found[q] = NAN;
    if (n <= 0) return;
    int64_t *sorted = malloc((size_t)n * sizeof *sorted);
    if (sorted == NULL) return;
    memcpy(sorted, values, (size_t)n * sizeof *sorted);
    qsort(sorted, (size_t)n, sizeof *sorted, by_value);
    for (int q = 0; q < N_QUANTILES; q++) {
        double position = QUANTILES[q] * (double)(n - 1);
        long low = (long)floor(position);
        long high = low + 1 < n ? low + 1 : low;
        double fraction = position - (double)low;
        found[q] = ((double)sorted[low] +
                    ((double)sorted[high] - (double)sorted[low]) * fraction) / 1e3;
    }
    free(sorted);
}

static void print_quantiles(FILE *out, const char *prefix, const int64_t *values, long n) {
    double found[N_QUANTILES];
    quantiles_us(values, n, found);
    for (int q = 0; q < N_QUANTILES; q++)
        fprintf(out, " %s%s_us=%.3f", prefix, QUANTILE_NAMES[q], found[q]);
}

void pacer_print_step_time(const Pacer *pacer, FILE *out) {
    double total = 0.0;
    for (long i = 0; i < pacer->steps; i++) total += (double)pacer->computation_ns[i];
    fprintf(out, "step_time steps=%ld", pacer->steps);
    print_quantiles(out, "", pacer->computation_ns, pacer->steps);
    fprintf(out, " mean_us=%.3f total_s=%.6f\n",
            pacer->steps ? total / (double)pacer->steps / 1e3 : NAN, total / 1e9);
}

void pacer_print_realtime(const Pacer *pacer, int priority, FILE *out) {
    long setup = pacer->setup_steps < pacer->steps ? pacer->setup_steps : pacer->steps;
    long n = pacer->steps - setup, misses = 0;
    for (long i = setup; i < pacer->steps; i++) misses += pacer->lateness_ns[i] > 0;
    double wall = pacer->has_t0 && n ? (double)(pacer->end - pacer->t0) * 1e-9 : 0.0;
    double h_s = pacer->h_ns * 1e-9;
    fprintf(out, "realtime steps=%ld step_us=%.6g deadline_us=%.6g misses=%ld miss_percent=%.4f",
            n, pacer->h_ns / 1e3, pacer->deadline_ns / 1e3, misses,
            n ? 100.0 * (double)misses / (double)n : 0.0);
    print_quantiles(out, "computation_", pacer->computation_ns + setup, n);
    print_quantiles(out, "lateness_", pacer->lateness_ns + setup, n);
    fprintf(out, " wall_time_s=%.6f real_time_factor=%.6f too_slow=%d priority=%d setup_us=",
            wall, wall > 0 ? (double)n * h_s / wall : NAN, 2 * misses > n, priority);
    for (long i = 0; i < setup; i++)
        fprintf(out, "%s%.3f", i ? "," : "", (double)pacer->computation_ns[i] / 1e3);
    fprintf(out, "\n");
}

int pacer_write_log(const Pacer *pacer, const char *path) {
    FILE *log = fopen(path, "wb");
    if (log == NULL) return -1;
    for (long i = 0; i < pacer->steps; i++)
        fprintf(log, "%ld %lld %lld\n", i + 1, (long long)pacer->computation_ns[i],
                (long long)pacer->lateness_ns[i]);
    return fclose(log) == 0 ? 0 : -1;
}

void pacer_free(Pacer *pacer) {
    free(pacer->computation_ns);
    free(pacer->lateness_ns);
    pacer->computation_ns = pacer->lateness_ns = NULL;
}
