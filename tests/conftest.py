import signal
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture
def sigint_raises():
    """SIGINT raises KeyboardInterrupt during the test, as in a program started from a terminal.

    A program a shell starts in the background (``cmd &``) starts with SIGINT ignored, and Python then leaves it
    ignored: the sweep keeps it so (a background job is not to be stopped by Ctrl-C), and a test of what a Ctrl-C
    does would find nothing to handle. CI's own runs of the suite were started that way.
    """
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
