"""Real time: pacing the master's macro steps to the wall clock, latency percentiles.

Imports nothing else of :mod:`scenarios.cosim`.
"""
