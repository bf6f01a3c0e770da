"""The project's own error types. The CLI turns these, and only these, into one-line messages
(exit 2); anything else is a bug and keeps its traceback."""

from __future__ import annotations


class ForcelocoError(Exception):
    """Base of every error forceloco raises on purpose (bad input, missing files, refusals)."""


class UsageError(ForcelocoError, ValueError):
    """A value, option or combination of options that cannot work; the message says the fix."""


class MissingFileError(ForcelocoError, FileNotFoundError):
    """A file or folder the user named does not exist."""
