/*
 * The C host's platform layer: all that differs between linux64 (and darwin64) and win64.
 *
 * The host logic (fmi2_cosim_host.c) and the pacing (host_pacing.c) call only these
 * functions; host_platform.c implements them with dlopen/clock_nanosleep on POSIX and
 * LoadLibrary/QueryPerformanceCounter/a waitable timer on Windows.
 */
#ifndef HOST_PLATFORM_H
#define HOST_PLATFORM_H

#include <stddef.h>
#include <stdint.h>

/* The FMI 2.0 binaries folder of this platform ("linux64", "win64", "darwin64") and the
 * shared library's suffix (".so", ".dll", ".dylib"). */
extern const char *const PLATFORM_FOLDER;
extern const char *const PLATFORM_SUFFIX;

/* Once at the start of main: stdout and stderr unbuffered/binary where it matters. */
void platform_init(void);

/* Load the shared library at path; NULL with the loader's message in error. */
void *platform_load(const char *path, char *error, size_t size);
/* The address of an exported function, or NULL. */
void *platform_symbol(void *library, const char *name);
void platform_unload(void *library);

/* path joined with the FMU's binary: DIR/binaries/<folder>/<id><suffix>, native separators. */
void platform_binary_path(const char *dir, const char *id, char *path, size_t size);

/* The RFC 3986 file URI of DIR/resources (DIR made absolute, native drive letters kept:
 * file:///home/u/x/resources, file:///C:/u/x/resources; bytes other than unreserved
 * characters, '/' and ':' percent-encoded). 0 on success, -1 if DIR cannot be resolved
 * or the URI does not fit. */
int platform_resource_uri(const char *dir, char *uri, size_t size);

/* A monotonic clock (ns). */
int64_t platform_now_ns(void);
/* Sleep until platform_now_ns() >= t (ns, absolute); may wake early, never much late
 * (Linux: clock_nanosleep TIMER_ABSTIME; Windows: a high-resolution waitable timer). */
void platform_sleep_until_ns(int64_t t);

/* Real-time scheduling for the calling thread: Linux SCHED_FIFO at priority (1 ... 99)
 * and all memory locked; Windows the REALTIME_PRIORITY_CLASS (HIGH without the
 * privilege) and THREAD_PRIORITY_TIME_CRITICAL. 0, or -1 with the reason in error. */
int platform_realtime_priority(int priority, char *error, size_t size);

/* Time since the operating system created this process (ns), -1 if unknown; its
 * resolution in *resolution_ns (Linux: one clock tick of /proc/self/stat, 10 ms;
 * Windows: GetProcessTimes, 100 ns). */
int64_t platform_since_process_start_ns(int64_t *resolution_ns);

#endif
