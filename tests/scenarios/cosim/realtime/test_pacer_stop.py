"""A stop request ends a real-time pacer's wait within a slice, not after the step h."""

from __future__ import annotations

import threading

from scenarios.cosim.realtime.pacer import RealTimePacer, RealTimeSettings


def test_a_stop_request_ends_a_long_wait_for_the_release():
    pacer = RealTimePacer(RealTimeSettings(step_s=3600.0, setup_steps=0), n_steps=3)
    pacer.before_step(1)  # sets T0: step 2 is released an hour later
    pacer.after_step(1)
    waiting = threading.Thread(target=pacer.before_step, args=(2,), daemon=True)
    waiting.start()
    waiting.join(0.3)
    assert waiting.is_alive()  # it does wait for the release ...
    pacer.request_stop()
    waiting.join(30.0)  # ... and ends after the stop (a bound, not a speed test)
    assert not waiting.is_alive()
    pacer.before_step(3)  # no more waiting once stopped
