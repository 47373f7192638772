/*
 * A small multi-threaded FMI 2.0 host for the tests of the Python FMUs' binary (the shim):
 * what libcosim-like tools with worker threads do to an FMU, on the AMB FMU.
 *
 *   amb_thread_host [--start-python] MODE DIR GUID X_VR FX_VR THREADS
 *
 * DIR is the extracted AMB FMU (its binary DIR/binaries/linux64/AMB.so is dlopened once), or
 * up to 4 such folders separated by ':' (copies of the FMU: as many copies of the binary in
 * the process, as with several FMUs); instance k is made by copy k % (number of folders).
 * With --start-python the host first starts the Python whose libpython it is linked
 * against (Py_InitializeEx, found with dlsym, then PyEval_SaveThread): the same source is
 * compiled with and without -lpython3.x, and a host linked against libpython that does
 * not pass the flag holds a libpython it has not started.
 *
 * MODE
 *   concurrent       THREADS threads wait at a barrier, then each calls fmi2Instantiate at
 *                    once (the first instantiation of the process), sets x = (k + 1) 1e-5 m
 *                    (thread k), steps once and prints "thread K fx FX".
 *   free-while-step  THREADS instances are instantiated one after the other; then THREADS
 *                    threads each loop fmi2SetReal/fmi2GetReal of x on their own instance
 *                    (the binary's direct path) while the main thread instantiates and frees
 *                    20 more instances; each thread then steps once and prints its fx.
 *   direct-cost      THREADS instances, then 10^6 fmi2SetReal + fmi2GetReal pairs of x on the
 *                    first (the binary's direct path, no Python): prints "ns per pair NS"
 *                    (benchmarks/bench_shim.py; the other instances lengthen the list).
 *   instantiate      one fmi2Instantiate (by the first copy) with the arguments of the environment variables
 *                    HOST_FMU_TYPE (0 = Model Exchange, 1 = co-simulation, default 1),
 *                    HOST_RESOURCES (the resource location; "-" = NULL; default the file URI
 *                    of the first DIR's resources) and the GUID given; prints "NULL" or "instance".
 *
 * Every logger message goes to stderr as "[NAME STATUS CATEGORY] MESSAGE". A failing FMI
 * call prints one line naming it and the thread and ends the host with exit 1; success is
 * exit 0 after freeing every instance.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#define PATH 4096
#define EXTRA_INSTANCES 20

#define MAX_COPIES 4

typedef struct {
    char resources[PATH];
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
} Binary;

static Binary g_copies[MAX_COPIES];
static int g_n_copies;
static const char *g_guid;
static fmi2ValueReference g_x_vr, g_fx_vr;
static pthread_barrier_t g_barrier;
static atomic_int g_stop;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    char text[PATH];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    fprintf(stderr, "[%s %d %s] %s\n", name ? name : "?", (int)status,
            category ? category : "?", text);
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

/* The one place every FMI status is checked. */
static void check(fmi2Status status, const char *call, int thread) {
    if (status != fmi2OK) {
        fprintf(stderr, "thread %d: %s returned status %d\n", thread, call, (int)status);
        exit(1);
    }
}

/* Instance k of the binary copy k % (number of copies). */
static const Binary *binary_of(int k) { return &g_copies[k % g_n_copies]; }

static fmi2Component instantiate(int k) {
    char name[64];
    snprintf(name, sizeof name, "amb%d", k);
    const Binary *fmu = binary_of(k);
    fmi2Component c = fmu->instantiate(name, fmi2CoSimulation, g_guid, fmu->resources,
                                       &CALLBACKS, fmi2False, fmi2False);
    if (c == NULL) {
        fprintf(stderr, "thread %d: fmi2Instantiate returned NULL\n", k);
        exit(1);
    }
    return c;
}

static void initialise(fmi2Component c, int k) {
    const Binary *fmu = binary_of(k);
    check(fmu->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", k);
    check(fmu->enter_init(c), "fmi2EnterInitializationMode", k);
    check(fmu->exit_init(c), "fmi2ExitInitializationMode", k);
}

/* x = (k + 1) 1e-5 m, one step of 1e-4 s, the force fx (N). */
static double force(fmi2Component c, int k) {
    const Binary *fmu = binary_of(k);
    double x = (k + 1) * 1e-5, fx = 0.0;
    check(fmu->set_real(c, &g_x_vr, 1, &x), "fmi2SetReal", k);
    check(fmu->do_step(c, 0.0, 1e-4, fmi2True), "fmi2DoStep", k);
    check(fmu->get_real(c, &g_fx_vr, 1, &fx), "fmi2GetReal", k);
    return fx;
}

static void finish(fmi2Component c, int k) {
    const Binary *fmu = binary_of(k);
    check(fmu->terminate(c), "fmi2Terminate", k);
    fmu->free_instance(c);
}

struct worker {
    int k;
    fmi2Component c;
    double fx;
    long loops;
};

static void *concurrent_worker(void *arg) {
    struct worker *w = arg;
    pthread_barrier_wait(&g_barrier);
    w->c = instantiate(w->k);
    initialise(w->c, w->k);
    w->fx = force(w->c, w->k);
    finish(w->c, w->k);
    return NULL;
}

/* Set and read back x on its own instance until told to stop: each value read must be the
 * value just written. */
static void *stepping_worker(void *arg) {
    struct worker *w = arg;
    pthread_barrier_wait(&g_barrier);
    const Binary *fmu = binary_of(w->k);
    while (!atomic_load(&g_stop)) {
        double x = 1e-6 * (double)(w->loops % 1000) + w->k, back = -1.0;
        check(fmu->set_real(w->c, &g_x_vr, 1, &x), "fmi2SetReal", w->k);
        check(fmu->get_real(w->c, &g_x_vr, 1, &back), "fmi2GetReal", w->k);
        if (back != x) {
            fprintf(stderr, "thread %d: x read back %.17g, written %.17g\n", w->k, back, x);
            exit(1);
        }
        w->loops++;
    }
    return NULL;
}

static void start_threads(struct worker *workers, pthread_t *threads, int n,
                          void *(*body)(void *)) {
    for (int k = 0; k < n; k++)
        if (pthread_create(&threads[k], NULL, body, &workers[k]) != 0) {
            fprintf(stderr, "cannot create thread %d\n", k);
            exit(1);
        }
}

static void join_threads(pthread_t *threads, int n) {
    for (int k = 0; k < n; k++) pthread_join(threads[k], NULL);
}

static int run_free_while_step(struct worker *workers, pthread_t *threads, int n) {
    for (int k = 0; k < n; k++) {
        workers[k].c = instantiate(k);
        initialise(workers[k].c, k);
    }
    pthread_barrier_init(&g_barrier, NULL, (unsigned)n + 1);
    start_threads(workers, threads, n, stepping_worker);
    pthread_barrier_wait(&g_barrier);
    for (int j = 0; j < EXTRA_INSTANCES; j++) { /* listed before the steppers' instances */
        fmi2Component extra = instantiate(n + j);
        initialise(extra, n + j);
        finish(extra, n + j);
    }
    atomic_store(&g_stop, 1);
    join_threads(threads, n);
    for (int k = 0; k < n; k++) {
        workers[k].fx = force(workers[k].c, k);
        finish(workers[k].c, k);
        printf("thread %d fx %.17g loops %ld\n", k, workers[k].fx, workers[k].loops);
    }
    return 0;
}

static int run_direct_cost(int n) {
    fmi2Component c[64];
    for (int k = 0; k < n; k++) {
        c[k] = instantiate(k);
        initialise(c[k], k);
    }
    const Binary *fmu = binary_of(0);
    const long pairs = 1000000;
    double sum = 0.0;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long j = 0; j < pairs; j++) {
        double x = 1e-9 * (double)(j % 1000), back = 0.0;
        check(fmu->set_real(c[0], &g_x_vr, 1, &x), "fmi2SetReal", 0);
        check(fmu->get_real(c[0], &g_x_vr, 1, &back), "fmi2GetReal", 0);
        sum += back;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec));
    printf("ns per pair %.2f (checksum %.6g)\n", ns / (double)pairs, sum);
    for (int k = 0; k < n; k++) finish(c[k], k);
    return 0;
}

static int run_instantiate(void) {
    const char *type = getenv("HOST_FMU_TYPE");
    const char *resources = getenv("HOST_RESOURCES");
    if (resources == NULL) resources = g_copies[0].resources;
    if (strcmp(resources, "-") == 0) resources = NULL;
    fmi2Type kind = type != NULL && strcmp(type, "0") == 0 ? fmi2ModelExchange
                                                           : fmi2CoSimulation;
    const Binary *fmu = &g_copies[0];
    fmi2Component c = fmu->instantiate("amb0", kind, g_guid, resources, &CALLBACKS, fmi2False,
                                      fmi2False);
    printf("%s\n", c == NULL ? "NULL" : "instance");
    if (c != NULL) fmu->free_instance(c);
    return 0;
}

static void *symbol(void *lib, const char *name) {
    void *found = dlsym(lib, name);
    if (found == NULL) {
        fprintf(stderr, "the FMU binary has no %s\n", name);
        exit(1);
    }
    return found;
}

static void load_binary(Binary *fmu, const char *dir) {
    char path[PATH];
    snprintf(path, sizeof path, "%s/binaries/linux64/AMB.so", dir);
    snprintf(fmu->resources, sizeof fmu->resources, "file://%s/resources", dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "cannot load %s: %s\n", path, dlerror());
        exit(1);
    }
    fmu->instantiate = (fmi2InstantiateTYPE *)symbol(lib, "fmi2Instantiate");
    fmu->free_instance = (fmi2FreeInstanceTYPE *)symbol(lib, "fmi2FreeInstance");
    fmu->setup = (fmi2SetupExperimentTYPE *)symbol(lib, "fmi2SetupExperiment");
    fmu->enter_init =
        (fmi2EnterInitializationModeTYPE *)symbol(lib, "fmi2EnterInitializationMode");
    fmu->exit_init = (fmi2ExitInitializationModeTYPE *)symbol(lib, "fmi2ExitInitializationMode");
    fmu->terminate = (fmi2TerminateTYPE *)symbol(lib, "fmi2Terminate");
    fmu->set_real = (fmi2SetRealTYPE *)symbol(lib, "fmi2SetReal");
    fmu->get_real = (fmi2GetRealTYPE *)symbol(lib, "fmi2GetReal");
    fmu->do_step = (fmi2DoStepTYPE *)symbol(lib, "fmi2DoStep");
}

static void start_python(void) {
    void (*init)(int) = (void (*)(int))dlsym(RTLD_DEFAULT, "Py_InitializeEx");
    void *(*save)(void) = (void *(*)(void))dlsym(RTLD_DEFAULT, "PyEval_SaveThread");
    if (init == NULL || save == NULL) {
        fprintf(stderr, "--start-python: this host is not linked against libpython\n");
        exit(1);
    }
    init(0);
    save(); /* the GIL released, as an embedding host does between its own Python calls */
}

int main(int argc, char **argv) {
    int arg = 1;
    if (argc > 1 && strcmp(argv[1], "--start-python") == 0) {
        start_python();
        arg++;
    }
    if (argc - arg != 6) {
        fprintf(stderr, "usage: %s [--start-python] MODE DIR GUID X_VR FX_VR THREADS\n",
                argv[0]);
        return 2;
    }
    const char *mode = argv[arg];
    g_guid = argv[arg + 2];
    g_x_vr = (fmi2ValueReference)strtoul(argv[arg + 3], NULL, 10);
    g_fx_vr = (fmi2ValueReference)strtoul(argv[arg + 4], NULL, 10);
    int n = atoi(argv[arg + 5]);
    if (n < 1 || n > 64) {
        fprintf(stderr, "THREADS must be 1..64, not %s\n", argv[arg + 5]);
        return 2;
    }
    char dirs[PATH];
    snprintf(dirs, sizeof dirs, "%s", argv[arg + 1]);
    for (char *dir = strtok(dirs, ":"); dir != NULL; dir = strtok(NULL, ":")) {
        if (g_n_copies == MAX_COPIES) {
            fprintf(stderr, "at most %d folders in DIR\n", MAX_COPIES);
            return 2;
        }
        load_binary(&g_copies[g_n_copies++], dir);
    }
    struct worker workers[64];
    pthread_t threads[64];
    for (int k = 0; k < n; k++) workers[k] = (struct worker){k, NULL, 0.0, 0};
    if (strcmp(mode, "instantiate") == 0) return run_instantiate();
    if (strcmp(mode, "free-while-step") == 0) return run_free_while_step(workers, threads, n);
    if (strcmp(mode, "direct-cost") == 0) return run_direct_cost(n);
    if (strcmp(mode, "concurrent") != 0) {
        fprintf(stderr, "unknown MODE %s (concurrent, free-while-step, direct-cost, "
                "instantiate)\n", mode);
        return 2;
    }
    pthread_barrier_init(&g_barrier, NULL, (unsigned)n);
    start_threads(workers, threads, n, concurrent_worker);
    join_threads(threads, n);
    for (int k = 0; k < n; k++) printf("thread %d fx %.17g\n", k, workers[k].fx);
    return 0;
}
