"""Force-driven interaction (§III-E, §IV-F): the leash command map, Lemma 1's bounds, the
heading reference, and a simulated elastic tether."""

from forceloco.interaction.heading import bidirectional_smooth, heading_reference
from forceloco.interaction.leash import (
    DEAD_ZONE,
    GAINS,
    CommandErrorBounds,
    command_error_bounds,
    leash_command,
    trained_limits,
)

__all__ = [
    "DEAD_ZONE",
    "GAINS",
    "CommandErrorBounds",
    "bidirectional_smooth",
    "command_error_bounds",
    "heading_reference",
    "leash_command",
    "trained_limits",
]
