"""Compiled kernels: the tooling every physics package compiles its hot paths with.

The lowest package of the project: it imports nothing of the project, and every other
package may import it (:mod:`kernels.compiled_kernel`, the ``@kernel`` decorator).
"""
