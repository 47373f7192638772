"""The ``msds`` command: argument parsing and the one-line error handling of every sub-command.

May import: every other sub-package of :mod:`scenarios`, :mod:`fmus` and the physics
packages; nothing imports it.
"""
