"""A simulated elastic leash: a tension-only spring from a handle to the trunk's back, and
the scripted handle paths of the leash trials (§IV-F, Fig. 10: straight, a 180° turn, small
circles; ours: a figure eight, stop-and-go, and a handle that walks round behind the robot)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from forceloco.errors import UsageError

PathName = Literal["straight", "turn180", "circle", "figure8", "stopgo", "behind"]
PATHS: tuple[str, ...] = ("straight", "turn180", "circle", "figure8", "stopgo", "behind")


@dataclass(frozen=True)
class Tether:
    """Spring with rest length (m) and stiffness (N/m) that only pulls (a slack leash pushes nothing)."""

    rest_length: float = 0.6
    stiffness: float = 60.0
    #: attachment point on the trunk's back, m, base frame (trunk origin at the centre)
    attach_base: tuple[float, float, float] = (-0.05, 0.0, 0.06)

    def force(self, handle: np.ndarray, attach: np.ndarray) -> np.ndarray:
        """Force on the robot (3,), N, world frame, from handle and attachment positions (3,), m."""
        d = np.asarray(handle, dtype=float) - np.asarray(attach, dtype=float)
        length = float(np.linalg.norm(d))
        stretch = length - self.rest_length
        if stretch <= 0.0 or length == 0.0:
            return np.zeros(3)
        return self.stiffness * stretch * d / length


@dataclass(frozen=True)
class HandlePath:
    """A handle walking a planar path at `speed` (m/s) after `start_s`, at height `height` (m).

    The path starts `lead` m ahead of the robot's start (on its x-axis, the robot facing +x)."""

    name: PathName = "straight"
    speed: float = 0.7
    start_s: float = 1.0
    height: float = 0.35
    lead: float = 0.75
    straight_m: float = 3.0  # turn180: the legs before and after the turn
    radius: float = 0.8  # turn180 and behind: turning radius, m
    #: circle and figure8: loop radius, m. The follower ends up near the loop's centre and must
    #: turn at the handle's angular rate speed/loop_radius; 1.2 m asks 0.58 rad/s, well inside
    #: the trained 1 rad/s (0.8 m asks 0.875 rad/s, and the robot lags at its yaw limit)
    loop_radius: float = 1.2
    #: stopgo: (start s, duration s) of each stop of the handle
    stops: tuple[tuple[float, float], ...] = ((6.0, 3.0), (13.0, 3.0))

    def __post_init__(self) -> None:
        if self.name not in PATHS:
            raise UsageError(f"unknown leash path {self.name!r}; choose one of {', '.join(PATHS)}")
        if not 0.0 < self.speed <= 1.5:
            raise UsageError(
                f"the handle's speed must lie in (0, 1.5] m/s (the trained forward range), got {self.speed}"
            )

    def planar(self, s: np.ndarray) -> np.ndarray:
        """Points (..., 2), m, at arc lengths s (...,) m, relative to the path's start."""
        s = np.asarray(s, dtype=float)
        r = self.loop_radius if self.name in ("circle", "figure8") else self.radius
        a = self.straight_m
        if self.name in ("straight", "stopgo"):
            return np.stack([s, np.zeros_like(s)], axis=-1)
        if self.name == "circle":
            return np.stack([r * np.sin(s / r), r - r * np.cos(s / r)], axis=-1)
        if self.name == "figure8":  # a left circle, then a right one, tangent at the start
            u = np.mod(s, 4 * np.pi * r)
            left = u < 2 * np.pi * r
            v = np.where(left, u, u - 2 * np.pi * r) / r
            side = np.where(left, 1.0, -1.0)
            return np.stack([r * np.sin(v), side * (r - r * np.cos(v))], axis=-1)
        if self.name == "behind":  # half round the robot (centre r behind the start), then away
            theta = np.clip(s, 0.0, np.pi * r) / r
            arc = np.stack([r * np.cos(theta) - r, r * np.sin(theta)], axis=-1)
            away = np.stack([-2 * r - (s - np.pi * r), np.zeros_like(s)], axis=-1)
            return np.where((s > np.pi * r)[..., None], away, arc)
        # turn180: straight along +x, a left half circle, straight back along −x
        theta = np.clip(s - a, 0.0, np.pi * r) / r
        arc = np.stack([a + r * np.sin(theta), r - r * np.cos(theta)], axis=-1)
        before = np.stack([s, np.zeros_like(s)], axis=-1)
        after = np.stack([a - (s - a - np.pi * r), np.full_like(s, 2 * r)], axis=-1)
        out = np.where((s < a)[..., None], before, arc)
        return np.where((s > a + np.pi * r)[..., None], after, out)

    def arc_length(self, t: float) -> float:
        """Distance walked by time t (s), m: at `speed` after `start_s`, minus stopgo's stops."""
        moving = max(0.0, t - self.start_s)
        if self.name == "stopgo":
            moving -= sum(min(max(0.0, t - start), length) for start, length in self.stops)
        return self.speed * moving

    def stop_times(self) -> tuple[tuple[float, float], ...]:
        """(start, duration) s of the handle's stops (stopgo only)."""
        return self.stops if self.name == "stopgo" else ()

    def handle(self, t: float, origin: np.ndarray) -> np.ndarray:
        """Handle position (3,), m, world frame, at time t (s) for a robot that started at origin (2,)."""
        xy = np.asarray(origin, dtype=float) + np.array([self.lead, 0.0]) + self.planar(self.arc_length(t))
        return np.array([xy[0], xy[1], self.height])

    def polyline(self, seconds: float, origin: np.ndarray, spacing: float = 0.01) -> np.ndarray:
        """The handle's planar path (K, 2), m, world frame, sampled every `spacing` m up to `seconds`."""
        s = np.arange(0.0, self.arc_length(seconds) + spacing, spacing)
        return np.asarray(origin, dtype=float) + np.array([self.lead, 0.0]) + self.planar(s)


def distance_to_path(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance (T,), m, from each planar point (T, 2) to the nearest vertex of a dense polyline (K, 2)."""
    d = np.linalg.norm(points[:, None, :] - polyline[None, :, :], axis=-1)
    return d.min(axis=1)
