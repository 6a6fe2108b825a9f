"""Where the exception of a signal handler may be raised: anywhere but inside a finalizer.

Python runs a signal's handler in the main thread between two bytecodes, wherever that thread is. Inside a
``__del__``, a :mod:`weakref` callback or a garbage-collection callback, the handler's exception is printed as
"Exception ignored" and dropped: the signal is lost. Worse, it may land between a finalizer's taking a lock and
its ``try`` that gives it back. xarray's file manager closes a file in ``__del__`` under the HDF5 lock; a
SIGTERM there leaves that lock held for good, and the next NetCDF write waits on it forever (the likely cause of a
reproduction that CI stopped by SIGTERM and that never ended). Handlers ask :func:`in_finalizer` first and, when
it says yes, leave the signal for later (:func:`handle_later`) instead of raising.
"""

import gc
import os
import threading
import weakref


def in_finalizer(frame):
    """True when ``frame`` (a handler's second argument) runs inside a finalizer, at any depth.

    A finalizer here is a ``__del__``, any function of :mod:`weakref` (``weakref.finalize`` and the
    dictionaries' callbacks live there), or a function in :data:`gc.callbacks`.

    Examples
    --------
    >>> import sys
    >>> in_finalizer(sys._getframe())
    False
    >>> class Finalized:
    ...     def __del__(self):
    ...         seen.append(in_finalizer(sys._getframe()))
    >>> seen = []
    >>> Finalized() and None
    >>> seen
    [True]
    """
    callbacks = {code for code in map(_code, gc.callbacks) if code is not None}
    while frame is not None:
        code = frame.f_code
        if code.co_name == "__del__" or code.co_filename == weakref.__file__ or code in callbacks:
            return True
        frame = frame.f_back
    return False


def handle_later(signum, delay=0.01):
    """Send ``signum`` to this process again in ``delay`` seconds, so that its handler runs once the finalizer
    it landed in is done (a finalizer is short: if the next one is running then, the same happens again)."""
    timer = threading.Timer(delay, os.kill, (os.getpid(), signum))
    timer.daemon = True
    try:
        timer.start()
    except RuntimeError:  # no new threads while the interpreter shuts down: it is ending anyway
        pass


def _code(function):
    """The code object of a plain function or a bound method; ``None`` for anything else."""
    return getattr(getattr(function, "__func__", function), "__code__", None)
