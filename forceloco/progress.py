"""Progress bars on a terminal only: redirected to a log (nohup, CI, `make demo > log`), a bar
would write a carriage-return update per step; long work prints a line per saved result there
instead."""

from __future__ import annotations

import sys


def bars(progress: bool) -> bool:
    """Whether to draw progress bars: asked for (`--progress`, the default) and stderr, where
    tqdm draws, is a terminal."""
    return progress and sys.stderr.isatty()
