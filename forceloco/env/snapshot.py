"""What the reward, termination and observation terms read after a control step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(slots=True)
class Snapshot:
    """Per-env quantities after a control step; N environments, legs FR, FL, RR, RL."""

    base_height: np.ndarray  # (N,) m, trunk origin above the floor
    base_lin_vel: np.ndarray  # (N, 3) m/s, base frame
    base_ang_vel: np.ndarray  # (N, 3) rad/s, base frame
    gravity: np.ndarray  # (N, 3) projected unit gravity, base frame
    joint_pos: np.ndarray  # (N, 12) rad, absolute
    joint_vel: np.ndarray  # (N, 12) rad/s
    joint_acc: np.ndarray  # (N, 12) rad/s², finite difference over one control step
    torques: np.ndarray  # (N, 12) N·m, applied
    actions: np.ndarray  # (N, 12) a_t
    last_actions: np.ndarray  # (N, 12) a_{t−1}
    command: np.ndarray  # (N, 3) (v_x m/s, v_y m/s, ω_z rad/s), base frame
    foot_xy: np.ndarray  # (N, 4, 2) m, base-centred, gravity-aligned, yaw-rotated frame
    foot_vel: np.ndarray  # (N, 4, 3) m/s, world frame
    contact: np.ndarray  # (N, 4) bool, vertical foot force > threshold
    first_contact: np.ndarray  # (N, 4) bool, touchdown after flight
    touchdown_air_time: np.ndarray  # (N, 4) s, air time T_i counted up to this step
    collision_force: np.ndarray  # (N, 9) N, contact force norm on thighs, calves, trunk
