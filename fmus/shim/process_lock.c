/*
 * The process lock of the Python FMUs' binaries (libmsds_fmi2_process.so, beside each
 * binary): every FMU of the project loaded in a process has its own copy of the shim, but
 * starting Python must happen once, in one thread. Each shim loads its own copy of this
 * library with RTLD_GLOBAL and uses the first one in the process's global scope
 * (dlsym(RTLD_DEFAULT, ...)): all of them find the same mutex.
 */
#include <pthread.h>

__attribute__((visibility("default"))) pthread_mutex_t msds_fmi2_process_lock =
    PTHREAD_MUTEX_INITIALIZER;
