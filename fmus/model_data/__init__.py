"""The model data of the units: the reference model file and its readers.

``reference_msds.toml`` is **the** model data file (rotor, AMBs, PID, operating
point; the default of every unit and run). Its readers sit here, below the
co-simulation layers, so that a unit reads model data without importing
:mod:`scenarios`, and each reader imports only the physics package it fills:

- :mod:`~fmus.model_data.records`: TOML -> frozen records, one-line errors (no physics);
- :mod:`~fmus.model_data.rotor_section`: ``[rotor]`` and ``[operation]`` (``rotor_fe``);
- :mod:`~fmus.model_data.amb_section`: ``[amb]`` (``amb_nmcm``);
- :mod:`~fmus.model_data.model`: the whole file as one :class:`MSDSModel` (all three).

May import: the physics packages, nothing of :mod:`fmus` outside this package, never
:mod:`scenarios`. Nothing is imported on import of this package.
"""
