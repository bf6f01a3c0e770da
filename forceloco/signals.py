"""Stop signals (SIGINT, SIGTERM) handled by the caller for the length of a `with` block:
training turns them into a checkpoint at the iteration boundary, the Go1 adapter into its
damping stop. The previous handlers come back when the block ends."""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

Handler = Callable[[int, FrameType | None], object] | signal.Handlers


@contextmanager
def stop_signals_handled(handler: Handler) -> Iterator[None]:
    """Within the block SIGINT and SIGTERM go to `handler` (a function of (signum, frame), or
    signal.SIG_IGN). Off the main thread, where Python cannot set handlers, it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
