"""A Go1 physics model with a payload body welded beneath the torso (the Fig. 6 trial)."""

from __future__ import annotations

import mujoco

from forceloco.robot import go1
from forceloco.robot.model import build_spec, with_friction_cone, with_home_pose

PAYLOAD_MASS = 8.5  # kg, ≈ 70 % of the robot (§IV-E)
PAYLOAD_SIZE = (0.10, 0.06, 0.025)  # m, box half-sizes
PAYLOAD_OFFSET = (0.0, 0.0, -0.085)  # m, below the trunk origin (trunk box half-height 0.057)


def payload_model(mass: float = PAYLOAD_MASS, cone: go1.FrictionCone = go1.FRICTION_CONE) -> mujoco.MjModel:
    """The training model with friction `cone` plus a rigid box of `mass` kg fixed under the trunk."""
    spec = build_spec(visual=False)
    add_payload(spec, mass)
    return with_friction_cone(with_home_pose(spec.compile()), cone)


def add_payload(spec: mujoco.MjSpec, mass: float = PAYLOAD_MASS) -> None:
    """Weld a rigid box of `mass` kg under the trunk: real mass and inertia, no collision
    geometry (it rides between the legs)."""
    trunk = spec.body("trunk")
    body = trunk.add_body()
    body.name = "payload"
    body.pos = list(PAYLOAD_OFFSET)
    sx, sy, sz = (2 * s for s in PAYLOAD_SIZE)
    body.mass = mass
    body.inertia = [mass / 12 * (sy**2 + sz**2), mass / 12 * (sx**2 + sz**2), mass / 12 * (sx**2 + sy**2)]
    body.explicitinertial = True
    geom = body.add_geom()
    geom.type = mujoco.mjtGeom.mjGEOM_BOX
    geom.size = list(PAYLOAD_SIZE)
    geom.contype = geom.conaffinity = 0
    geom.mass = 0.0
    geom.rgba = [0.8, 0.5, 0.1, 1.0]
