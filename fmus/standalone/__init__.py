"""Standalone FMUs: the units as FMI 2.0 co-simulation FMUs that carry no Python.

Built by ``msds build --standalone`` (:func:`fmus.standalone.build.build_standalone_fmus`):
the units' entry kernels compiled to object code for linux64 and win64
(:mod:`.kernel_objects`), a generic FMI layer in C (``c/``), and the model data the
Python units compute at build time (:mod:`.unit_plans`, :mod:`.model_data`).
"""
