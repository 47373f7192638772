/*
 * The C host's platform layer (see host_platform.h): POSIX (Linux, macOS) and Windows.
 */
#ifndef _WIN32
#define _GNU_SOURCE
#endif

#include "host_platform.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* DIR's bytes percent-encoded after prefix, then "/resources" (shared by both platforms). */
static int encode_uri(const char *prefix, const char *path, char *uri, size_t size) {
    static const char HEX[] = "0123456789ABCDEF";
    size_t n = 0, length = strlen(prefix);
    if (length >= size) return -1;
    memcpy(uri, prefix, length);
    n = length;
    for (const unsigned char *p = (const unsigned char *)path; *p; p++) {
        int plain = (*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') ||
                    (*p >= '0' && *p <= '9') || strchr("-._~/:", *p) != NULL;
        if (n + 4 >= size) return -1;
        if (plain) {
            uri[n++] = (char)*p;
        } else {
            uri[n++] = '%';
            uri[n++] = HEX[*p >> 4];
            uri[n++] = HEX[*p & 15];
        }
    }
    while (n > length && uri[n - 1] == '/') n--; /* no "//resources" */
    if (n + sizeof "/resources" > size) return -1;
    memcpy(uri + n, "/resources", sizeof "/resources");
    return 0;
}

#ifdef _WIN32 /* ------------------------------------------------------------- Windows */

#define WIN32_LEAN_AND_MEAN
#include <fcntl.h>
#include <io.h>
#include <windows.h>

#ifndef CREATE_WAITABLE_TIMER_HIGH_RESOLUTION
#define CREATE_WAITABLE_TIMER_HIGH_RESOLUTION 0x00000002
#endif

const char *const PLATFORM_FOLDER = "win64";
const char *const PLATFORM_SUFFIX = ".dll";

static LARGE_INTEGER frequency;
static HANDLE timer;

void platform_init(void) {
    QueryPerformanceFrequency(&frequency);
    /* "\n" stays "\n" on the pipes, as on Linux (files are opened "wb" by the host) */
    _setmode(_fileno(stdout), _O_BINARY);
    _setmode(_fileno(stderr), _O_BINARY);
}

void *platform_load(const char *path, char *error, size_t size) {
    char full[MAX_PATH * 4];
    DWORD n = GetFullPathNameA(path, sizeof full, full, NULL);
    if (n == 0 || n >= sizeof full) {
        snprintf(error, size, "cannot resolve the path (error %lu)", GetLastError());
        return NULL;
    }
    /* the DLL's own folder first for its dependencies, as FMI 2.0 asks */
    HMODULE library = LoadLibraryExA(full, NULL, LOAD_WITH_ALTERED_SEARCH_PATH);
    if (library == NULL) {
        DWORD code = GetLastError();
        char text[512] = "";
        FormatMessageA(FORMAT_MESSAGE_FROM_SYSTEM | FORMAT_MESSAGE_IGNORE_INSERTS, NULL, code,
                       0, text, sizeof text, NULL);
        text[strcspn(text, "\r\n")] = '\0';
        snprintf(error, size, "LoadLibrary error %lu: %s", code, text);
    }
    return (void *)library;
}

void *platform_symbol(void *library, const char *name) {
    return (void *)GetProcAddress((HMODULE)library, name);
}

void platform_unload(void *library) { FreeLibrary((HMODULE)library); }

void platform_binary_path(const char *dir, const char *id, char *path, size_t size) {
    snprintf(path, size, "%s\\binaries\\%s\\%s%s", dir, PLATFORM_FOLDER, id, PLATFORM_SUFFIX);
}

int platform_resource_uri(const char *dir, char *uri, size_t size) {
    char full[MAX_PATH * 4];
    DWORD n = GetFullPathNameA(dir, sizeof full, full, NULL);
    if (n == 0 || n >= sizeof full) return -1;
    for (char *p = full; *p; p++)
        if (*p == '\\') *p = '/';
    if (full[0] == '/' && full[1] == '/') /* UNC \\server\share: file://server/share */
        return encode_uri("file:", full, uri, size);
    return encode_uri("file:///", full, uri, size); /* C:/x: file:///C:/x */
}

int64_t platform_now_ns(void) {
    LARGE_INTEGER count;
    QueryPerformanceCounter(&count);
    int64_t f = frequency.QuadPart, c = count.QuadPart;
    return c / f * 1000000000 + c % f * 1000000000 / f;
}

void platform_sleep_until_ns(int64_t t) {
    if (timer == NULL) {
        timer = CreateWaitableTimerExW(NULL, NULL, CREATE_WAITABLE_TIMER_HIGH_RESOLUTION,
                                       TIMER_ALL_ACCESS);
        if (timer == NULL) timer = CreateWaitableTimerW(NULL, TRUE, NULL);
        if (timer == NULL) return; /* the caller's spin does the waiting */
    }
    int64_t ahead = t - platform_now_ns();
    if (ahead <= 0) return;
    LARGE_INTEGER due;
    due.QuadPart = -(ahead / 100); /* relative, 100 ns units */
    if (due.QuadPart == 0) return;
    if (SetWaitableTimer(timer, &due, 0, NULL, NULL, FALSE))
        WaitForSingleObject(timer, INFINITE);
}

int platform_realtime_priority(int priority, char *error, size_t size) {
    (void)priority;
    if (!SetPriorityClass(GetCurrentProcess(), REALTIME_PRIORITY_CLASS) ||
        !SetThreadPriority(GetCurrentThread(), THREAD_PRIORITY_TIME_CRITICAL)) {
        snprintf(error, size, "SetPriorityClass/SetThreadPriority error %lu", GetLastError());
        return -1;
    }
    return 0;
}

int64_t platform_since_process_start_ns(int64_t *resolution_ns) {
    FILETIME created, exited, kernel, user, now;
    *resolution_ns = 100;
    if (!GetProcessTimes(GetCurrentProcess(), &created, &exited, &kernel, &user)) return -1;
    GetSystemTimePreciseAsFileTime(&now);
    ULARGE_INTEGER a, b;
    a.LowPart = created.dwLowDateTime;
    a.HighPart = created.dwHighDateTime;
    b.LowPart = now.dwLowDateTime;
    b.HighPart = now.dwHighDateTime;
    return (int64_t)(b.QuadPart - a.QuadPart) * 100;
}

#else /* --------------------------------------------------------- POSIX: Linux, macOS */

#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#ifdef __APPLE__
const char *const PLATFORM_FOLDER = "darwin64";
const char *const PLATFORM_SUFFIX = ".dylib";
#else
const char *const PLATFORM_FOLDER = "linux64";
const char *const PLATFORM_SUFFIX = ".so";
#endif

void platform_init(void) {}

void *platform_load(const char *path, char *error, size_t size) {
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (library == NULL) snprintf(error, size, "%s", dlerror());
    return library;
}

void *platform_symbol(void *library, const char *name) { return dlsym(library, name); }

void platform_unload(void *library) { dlclose(library); }

void platform_binary_path(const char *dir, const char *id, char *path, size_t size) {
    snprintf(path, size, "%s/binaries/%s/%s%s", dir, PLATFORM_FOLDER, id, PLATFORM_SUFFIX);
}

int platform_resource_uri(const char *dir, char *uri, size_t size) {
    char full[PATH_MAX];
    if (realpath(dir, full) == NULL) return -1;
    return encode_uri("file://", full, uri, size); /* /home/u/x: file:///home/u/x */
}

int64_t platform_now_ns(void) {
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (int64_t)now.tv_sec * 1000000000 + now.tv_nsec;
}

void platform_sleep_until_ns(int64_t t) {
#ifdef __APPLE__ /* no clock_nanosleep: a relative sleep, the caller's spin corrects it */
    int64_t ahead = t - platform_now_ns();
    if (ahead <= 0) return;
    struct timespec wait = {(time_t)(ahead / 1000000000), (long)(ahead % 1000000000)};
    nanosleep(&wait, NULL);
#else
    struct timespec due = {(time_t)(t / 1000000000), (long)(t % 1000000000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &due, NULL) != 0) {
        /* EINTR: sleep on to the same absolute time */
    }
#endif
}

int platform_realtime_priority(int priority, char *error, size_t size) {
#ifdef __APPLE__
    (void)priority;
    snprintf(error, size, "not implemented on macOS");
    return -1;
#else
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) { /* no page faults while stepping */
        snprintf(error, size, "mlockall: %s", strerror(errno));
        return -1;
    }
    struct sched_param param = {.sched_priority = priority};
    if (sched_setscheduler(0, SCHED_FIFO, &param) != 0) {
        snprintf(error, size, "sched_setscheduler SCHED_FIFO %d: %s", priority, strerror(errno));
        munlockall();
        return -1;
    }
    return 0;
#endif
}

int64_t platform_since_process_start_ns(int64_t *resolution_ns) {
#ifdef __APPLE__
    *resolution_ns = 0;
    return -1;
#else
    long ticks = sysconf(_SC_CLK_TCK);
    *resolution_ns = ticks > 0 ? 1000000000 / ticks : 0;
    FILE *stat = fopen("/proc/self/stat", "r");
    if (stat == NULL || ticks <= 0) {
        if (stat) fclose(stat);
        return -1;
    }
    char text[1024];
    size_t n = fread(text, 1, sizeof text - 1, stat);
    fclose(stat);
    text[n] = '\0';
    char *p = strrchr(text, ')'); /* after the command name, which may hold spaces */
    if (p == NULL) return -1;
    /* fields 3 (state) ... 22 (starttime, clock ticks after boot) */
    unsigned long long start = 0;
    int field = 2;
    for (char *token = strtok(p + 1, " "); token; token = strtok(NULL, " "))
        if (++field == 22) {
            start = strtoull(token, NULL, 10);
            break;
        }
    if (field != 22) return -1;
    struct timespec boot;
    clock_gettime(CLOCK_BOOTTIME, &boot);
    int64_t now = (int64_t)boot.tv_sec * 1000000000 + boot.tv_nsec;
    return now - (int64_t)(start * (1000000000ULL / (unsigned long long)ticks));
#endif
}

#endif
