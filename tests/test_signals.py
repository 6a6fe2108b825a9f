"""A signal that lands in a finalizer is handled after it, by the command line's handler and by the sweep's."""

import gc
import signal
import sys
import threading
import time
import weakref

import pytest

from sandspin import sweeps as sw
from sandspin._signals import in_finalizer
from sandspin.cli import _Interrupted, _signals_as_exceptions


class _HoldsALock:
    """A finalizer shaped like xarray's file manager's: it takes a lock, then gives it back in a ``try``.
    The signal lands in between, where a handler's exception would leave the lock held for good."""

    def __init__(self, lock, signum):
        self.lock, self.signum = lock, signum

    def __del__(self):
        self.lock.acquire()
        signal.raise_signal(self.signum)  # its handler runs here, before the try
        try:
            pass
        finally:
            self.lock.release()


def _wait_for_the_signal():
    """Run Python code for up to 5 s (a handler runs between bytecodes); fail if no exception came."""
    end = time.monotonic() + 5
    while time.monotonic() < end:
        sum(range(100))
    pytest.fail("the signal was lost")


def test_a_sigterm_in_a_finalizer_is_raised_after_it_and_the_lock_is_given_back(capfd):
    """The likely cause of a reproduction that CI stopped by SIGTERM and that never ended: the exception, raised
    inside xarray's ``__del__``, is dropped, and the HDF5 lock that ``__del__`` holds is never given back."""
    lock = threading.Lock()
    with pytest.raises(_Interrupted) as stopped, _signals_as_exceptions():
        _HoldsALock(lock, signal.SIGTERM)
        _wait_for_the_signal()
    assert stopped.value.signal == signal.SIGTERM
    assert lock.acquire(blocking=False), "the finalizer's lock is still held"
    lock.release()
    assert "Exception ignored" not in capfd.readouterr().err


def test_a_sigint_in_a_finalizer_stops_the_sweep_where_it_may_and_the_lock_is_given_back(capfd, sigint_raises):
    lock = threading.Lock()
    with pytest.raises(KeyboardInterrupt), sw._interruptible() as interrupted:
        _HoldsALock(lock, signal.SIGINT)
        interrupted()
        pytest.fail("the interrupt was lost")
    assert lock.acquire(blocking=False), "the finalizer's lock is still held"
    lock.release()
    assert "Exception ignored" not in capfd.readouterr().err


def test_finalizers_are_told_from_ordinary_code():
    """``__del__``, a ``weakref.finalize`` and a garbage-collection callback are finalizers, at any depth."""
    seen = []

    def look():
        seen.append(in_finalizer(sys._getframe()))

    class Deleted:
        def __del__(self):
            look()

    class Target:
        pass

    def on_collection(phase, info):
        if phase == "start":
            look()

    look()
    Deleted()
    target = Target()
    weakref.finalize(target, look)
    del target
    gc.callbacks.append(on_collection)
    try:
        gc.collect()
    finally:
        gc.callbacks.remove(on_collection)
    look()
    assert seen == [False, True, True, True, False]
