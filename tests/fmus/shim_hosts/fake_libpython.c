/*
 * A stand-in for another Python's shared library (libpython3.12.so.1.0), for the tests: a
 * host linked against it holds, in the process's global scope, a Python of another version
 * that it has not started. Only what the FMUs' binary asks first is defined.
 */
int Py_IsInitialized(void) { return 0; }

const char *Py_GetVersion(void) { return "3.12.1 (stand-in for the tests)"; }
