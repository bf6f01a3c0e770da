"""forceloco.signals: SIGINT and SIGTERM reach the block's handler, and the previous handlers
come back after it, also when the block raises."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from forceloco.signals import STOP_SIGNALS, stop_signals_handled


@pytest.fixture
def own_handlers():
    """Distinct handlers on both signals for the test, so a restore is observable."""
    marks = {s: (lambda signum, frame: None) for s in STOP_SIGNALS}
    before = {s: signal.signal(s, marks[s]) for s in STOP_SIGNALS}
    yield marks
    for s, old in before.items():
        signal.signal(s, old)


def test_both_signals_reach_the_handler_and_the_old_ones_come_back(own_handlers):
    got = []
    with stop_signals_handled(lambda signum, frame: got.append(signum)):
        for s in STOP_SIGNALS:
            os.kill(os.getpid(), s)  # a Python handler runs before the next bytecode
    assert got == list(STOP_SIGNALS)
    assert {s: signal.getsignal(s) for s in STOP_SIGNALS} == own_handlers


def test_ignored_signals_are_restored_after_an_exception(own_handlers):
    with pytest.raises(RuntimeError), stop_signals_handled(signal.SIG_IGN):
        assert all(signal.getsignal(s) is signal.SIG_IGN for s in STOP_SIGNALS)
        os.kill(os.getpid(), signal.SIGINT)  # ignored: the test goes on
        raise RuntimeError
    assert {s: signal.getsignal(s) for s in STOP_SIGNALS} == own_handlers


def test_off_the_main_thread_it_leaves_the_handlers_alone(own_handlers):
    seen = []

    def worker() -> None:
        with stop_signals_handled(signal.SIG_IGN):
            seen.append({s: signal.getsignal(s) for s in STOP_SIGNALS})

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert seen == [own_handlers]
