"""Ctrl-C stops a long step: World.step, VecWorld.step and Lesson.run hear SIGINT."""

import _thread
import signal
import threading
import time

import pytest

from teachbots import Lesson, VecWorld, World


@pytest.fixture(autouse=True)
def python_handles_sigint():
    """Python's own SIGINT handler in place, as in an interactive session: a process started
    in the background of a non-interactive shell inherits SIGINT ignored, and then Python
    installs no handler, and `_thread.interrupt_main` (like a real Ctrl-C) does nothing."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def interrupted(call, after_s=0.3):
    """Run `call` with a Ctrl-C (SIGINT's KeyboardInterrupt) sent `after_s` into it; the
    seconds until the KeyboardInterrupt arrived."""
    timer = threading.Timer(after_s, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
            time.sleep(60)  # an interrupt held back until the call returned arrives here
    finally:
        timer.cancel()
    return time.monotonic() - start


def test_ctrl_c_stops_a_long_vec_world_step():
    v = VecWorld(64, "multi-target", seed=1, threads=2)
    k = 20_000  # tens of seconds of work
    assert interrupted(lambda: v.step(k)) < 3.0
    t = v.time_ms()
    # Stopped between chunks: every world ran the same whole number of steps, not all k.
    assert (t == t[0]).all() and 0 < t[0] < k * 32
    v.step(3)  # and the batch steps on
    assert (v.time_ms() == t[0] + 3 * 32).all()


def test_ctrl_c_stops_a_long_world_step_and_lesson():
    w = World("multi-target", seed=1)
    assert interrupted(lambda: w.step(2_000_000)) < 3.0
    assert 0 < w.steps < 2_000_000
    lesson = Lesson("scripted", seed=1)
    assert interrupted(lambda: lesson.run(200_000.0)) < 3.0
    assert 0 < lesson.time_ms < 200_000_000
    python = Lesson(lambda now, lights: None, seed=1)
    assert interrupted(lambda: python.run(200_000.0)) < 3.0
