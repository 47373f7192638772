/* The stand-ins of numba's runtime for the standalone FMUs (numba_runtime.c). */
#ifndef MSDS_NUMBA_RUNTIME_H
#define MSDS_NUMBA_RUNTIME_H
#include <stddef.h>
#include <stdint.h>

/* An entry kernel: int64 status = entry(args, dims) (fmus/standalone/kernel_objects.py). */
typedef int64_t (*msds_entry_fn)(void **args, const int64_t *dims);

/* 1 (and the message) if a kernel of this thread failed since the last call; clears it. */
int msds_rt_take_error(char *message, size_t size);

/* The entries, in the order of the model data's kernel indices (kernel_table.c, generated). */
extern const msds_entry_fn msds_entries[];
extern const uint32_t msds_entry_count;
#endif
