"""Unitree Go1 facts shared by simulation and hardware: joint order, nominal pose, gains, limits.

The canonical order is Menagerie's and the Go1 SDK's: legs FR, FL, RR, RL, each (hip, thigh,
calf). Every array of 12 joint values in forceloco uses it; every array of 4 feet uses LEGS.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

LEGS: tuple[str, ...] = ("FR", "FL", "RR", "RL")
JOINT_KINDS: tuple[str, ...] = ("hip", "thigh", "calf")
#: joint names in canonical order, as named in the Menagerie-derived model (`FR_hip_joint`, ...)
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{kind}_joint" for leg in LEGS for kind in JOINT_KINDS)
NUM_JOINTS = len(JOINT_NAMES)

BASE_BODY = "trunk"
#: bodies whose floor contact is penalised (Table II "collision")
COLLISION_BODIES: tuple[str, ...] = (
    *tuple(f"{leg}_{part}" for leg in LEGS for part in ("thigh", "calf")),
    BASE_BODY,
)
#: bodies whose floor contact ends an episode: the trunk (base) alone, as legged_gym's
#: `terminate_after_contacts_on = ["base"]`; hips, thighs and calves on the floor are only
#: penalised (docs/design.md, "Falls")
TERMINATION_BODIES: tuple[str, ...] = (BASE_BODY,)

#: q_nominal per leg (hip, thigh, calf), rad (§III-C)
NOMINAL_LEG = (0.0, 1.0, -2.0)
Q_NOMINAL = np.tile(np.array(NOMINAL_LEG), len(LEGS))
NOMINAL_HEIGHT = 0.26  # m (§III-F)
GRAVITY = 9.81  # m/s², |g| of the simulation (MuJoCo's default)
ACTION_SCALE = 0.2  # q_des = q_nominal + 0.2 a (§III-C)

KP = 30.0  # N·m/rad (§IV-B deployment gains)
KD = 1.0  # N·m·s/rad
#: torque limits per joint kind, N·m (Menagerie's forceranges)
TORQUE_LIMIT_LEG = (23.7, 23.7, 35.55)
TORQUE_LIMIT = np.tile(np.array(TORQUE_LIMIT_LEG), len(LEGS))

#: joint position limits per joint kind, rad (Menagerie)
JOINT_LOWER_LEG = (-0.863, -0.686, -2.818)
JOINT_UPPER_LEG = (0.863, 4.501, -0.888)
JOINT_LOWER = np.tile(np.array(JOINT_LOWER_LEG), len(LEGS))
JOINT_UPPER = np.tile(np.array(JOINT_UPPER_LEG), len(LEGS))

#: Menagerie's published masses, kg
TRUNK_MASS = 5.204
TOTAL_MASS = 12.743

PHYSICS_DT = 0.005  # s
SUBSTEPS = 4
CONTROL_DT = PHYSICS_DT * SUBSTEPS  # 0.02 s, 50 Hz
#: friction cone of the feet-floor contacts (docs/physics.md#friction-cone): MuJoCo's
#: pyramidal one holds μN along the world axes but μN/√2 at 45° to them; elliptic is
#: Coulomb's isotropic cone
FrictionCone = Literal["pyramidal", "elliptic"]
#: the cone that training, evaluation and the single-robot sim use unless told otherwise
FRICTION_CONE: FrictionCone = "pyramidal"


def soft_joint_limits(fraction: float = 0.9) -> tuple[np.ndarray, np.ndarray]:
    """Soft limits (lower, upper), rad, (12,): `fraction` of each range about its midpoint."""
    mid = 0.5 * (JOINT_LOWER + JOINT_UPPER)
    half = 0.5 * (JOINT_UPPER - JOINT_LOWER) * fraction
    return mid - half, mid + half
