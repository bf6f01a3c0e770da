"""Progress bars only where someone watches: asked for, and stderr a terminal."""

import io
import sys

import pytest

from forceloco.progress import bars


class Terminal(io.StringIO):
    """A stand-in stderr that says it is a terminal."""

    def isatty(self):
        return True


@pytest.mark.parametrize(
    ("asked", "terminal", "drawn"), [(True, True, True), (True, False, False), (False, True, False)]
)
def test_bars_need_both_the_flag_and_a_terminal(monkeypatch, asked, terminal, drawn):
    monkeypatch.setattr(sys, "stderr", Terminal() if terminal else io.StringIO())
    assert bars(asked) is drawn
