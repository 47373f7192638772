/*
 * Step timing and real-time pacing of the C host, mirroring scenarios/cosim/realtime/pacer.py
 * (RealTimePacer, RealTimeReport) and scenarios/cosim/realtime/latency.py (percentiles_us).
 *
 * Unpaced, every step's computation (wall time from its start to its end, the units'
 * SetReal/DoStep/GetReal; the CSV row is written after the end) is recorded. Paced
 * (plan "realtime 1"), as --realtime: the first setup_steps steps (default 1) run
 * unpaced and end at T0; paced step j = k - setup_steps is released at T0 + (j-1) h
 * and due at its release + deadline (default h, so due at T0 + j h). Before a release
 * the host sleeps to spin_s before it (absolute: clock_nanosleep TIMER_ABSTIME on Linux,
 * a high-resolution waitable timer on Windows) and spins on the clock for the rest; a
 * step released late starts at once. Recorded per step: the computation (end minus the
 * release or the late start) and the lateness (end minus the deadline; > 0 is a miss).
 */
#ifndef HOST_PACING_H
#define HOST_PACING_H

#include <stdint.h>
#include <stdio.h>

typedef struct {
    int realtime;                 /* 0: timed only; 1: paced */
    double h_ns, deadline_ns;     /* macro step, deadline after the release (ns) */
    int64_t spin_ns;              /* spin instead of sleeping this long before a release */
    long setup_steps, n_steps;    /* unpaced set-up steps (paced runs), steps of the run */
    int64_t *computation_ns, *lateness_ns; /* per step, allocated once */
    int64_t t0, started, end;
    int has_t0;
    long steps;                   /* steps recorded */
} Pacer;

/* 0, or -1 when the arrays cannot be allocated. */
int pacer_init(Pacer *pacer, int realtime, double step_s, double deadline_s, double spin_s,
               long setup_steps, long n_steps);
void pacer_before_step(Pacer *pacer, long k); /* k = 1 ... n_steps */
void pacer_after_step(Pacer *pacer, long k);
/* "step_time steps=... median_us=... p99_us=... p999_us=... max_us=... mean_us=...
 *  total_s=...": every step's computation (all steps, set-up steps included). */
void pacer_print_step_time(const Pacer *pacer, FILE *out);
/* "realtime steps=... step_us=... deadline_us=... misses=... miss_percent=...
 *  computation_{median,p99,p999,max}_us=... lateness_{median,p99,p999,max}_us=...
 *  wall_time_s=... real_time_factor=... too_slow=0|1 priority=P setup_us=a,b": the paced
 *  steps, as RealTimeReport (priority: the real-time priority in force, 0 = none). */
void pacer_print_realtime(const Pacer *pacer, int priority, FILE *out);
/* Write "k computation_ns lateness_ns" per recorded step (lateness 0 unpaced and in the
 * set-up steps) to path; 0, or -1 if it cannot be written. */
int pacer_write_log(const Pacer *pacer, const char *path);
void pacer_free(Pacer *pacer);

#endif
