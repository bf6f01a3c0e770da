"""Observation layouts (names, slices, units, frames): the one definition that the env, the
networks, the exporter and the runtime all use (eq. (2), §III-B)."""

from __future__ import annotations

from dataclasses import dataclass

from forceloco.robot.go1 import NUM_JOINTS


@dataclass(frozen=True)
class Segment:
    name: str
    size: int
    unit: str
    frame: str = "base"


@dataclass(frozen=True)
class Layout:
    """An ordered list of segments laid end to end in one vector."""

    segments: tuple[Segment, ...]

    @property
    def size(self) -> int:
        return sum(s.size for s in self.segments)

    def slice(self, name: str) -> slice:
        start = 0
        for seg in self.segments:
            if seg.name == name:
                return slice(start, start + seg.size)
            start += seg.size
        raise KeyError(f"no segment {name!r} in layout ({', '.join(self.names)})")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.segments)


#: o_t, 45 values in physical units; q relative to q_nominal
POLICY = Layout(
    (
        Segment("ang_vel", 3, "rad/s"),
        Segment("gravity", 3, "unit vector"),
        Segment("joint_pos", NUM_JOINTS, "rad, minus q_nominal", "joint"),
        Segment("joint_vel", NUM_JOINTS, "rad/s", "joint"),
        Segment("last_action", NUM_JOINTS, "action units (q_des = q_nominal + 0.2 a)", "joint"),
        Segment("command", 3, "m/s, m/s, rad/s"),
    )
)
#: supervision targets y = [v; ξ]
TARGETS = Layout((Segment("lin_vel", 3, "m/s"), Segment("force", 3, "N")))
#: s_t = [o_t (noise-free); v_t; ξ_t], 51 values
CRITIC = Layout(POLICY.segments + TARGETS.segments)
HISTORY_LENGTH = 10
#: h_t = [o_t; o_{t−1}; …; o_{t−9}], newest first, 450 values
HISTORY_SIZE = HISTORY_LENGTH * POLICY.size
