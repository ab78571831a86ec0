"""RABBIT as an MJCF model for MuJoCo: the stance-phase chain, inertias and torques.

MuJoCo's tree has to start at the pinned stance foot, so its hinges are the chain's relative
angles foot → stance tibia → stance femur → torso → swing femur → swing tibia, not the paper's
coordinates. They are linear in q: qpos = QPOS_FROM_Q q (and qvel likewise), i.e.
(θ_tibia1, θ_femur1 − θ_tibia1, θ_torso − θ_femur1, q2, θ_tibia2 − θ_femur2)
= (q1 − q3 + q5, q3, −q1, q2, −q4).
Every hinge turns about −y, so that a positive angle is counter-clockwise in the (x, z) plane
like the model's θ. The motors' gears (−1 on the stance hip and the swing knee) make
``ctrl`` = u.
"""

import numpy as np

from core.models.mjcf_planar import header, number
from core.models.rabbit.params import (COM, FEMUR, GRAVITY, INERTIA, LENGTH, MASS, TIBIA,
                                       TORSO, VISCOUS)

QPOS_FROM_Q = np.array([[1.0, 0.0, -1.0, 0.0, 1.0],
                        [0.0, 0.0, 1.0, 0.0, 0.0],
                        [-1.0, 0.0, 0.0, 0.0, 0.0],
                        [0.0, 1.0, 0.0, 0.0, 0.0],
                        [0.0, 0.0, 0.0, -1.0, 0.0]])
JOINTS = ("foot", "stance_knee", "stance_hip", "swing_hip", "swing_knee")
BODIES = ("stance_tibia", "stance_femur", "torso", "swing_femur", "swing_tibia")


def mjcf(p, timestep: float = 0.001, floating: bool = False, damping: bool = False) -> str:
    """MJCF text of the model with parameter vector ``p``.

    ``floating`` puts slide joints x and z in front of the foot hinge: the 7-DOF extended
    model, qpos = (x₁, z₁, QPOS_FROM_Q q). ``damping`` writes the viscous friction F_v as joint
    damping; the Coulomb friction F_s is never written (MuJoCo's frictionloss is a soft
    constraint, not F_s sgn(q̇)), nor the slope (gravity stays vertical; the slope only places
    the ground). Inertias are explicit (``inertiafromgeom="false"``); the capsules are for
    looking at only. Sites mark the swing foot and the torso top.
    """
    f = number
    lt, lf, lT = p[LENGTH + TIBIA], p[LENGTH + FEMUR], p[LENGTH + TORSO]
    kind = (TIBIA, FEMUR, TORSO, FEMUR, TIBIA)
    # body origin in its parent's frame; the link's far end and centre of mass along local z
    # (the stance leg is read from the foot upwards, so its links extend along −z)
    origin = (0.0, -lt, -lf, 0.0, lf)
    end = (-lt, -lf, lT, lf, lt)
    centre = (-(lt - p[COM + TIBIA]), -(lf - p[COM + FEMUR]), p[COM + TORSO],
              p[COM + FEMUR], p[COM + TIBIA])
    friction = (0.0, p[VISCOUS + 2], p[VISCOUS + 0], p[VISCOUS + 1], p[VISCOUS + 3])
    xml = header("rabbit", timestep, p[GRAVITY])
    indent = "    "
    for i in range(5):
        k = kind[i]
        xml.append(f'{indent}<body name="{BODIES[i]}" pos="0 0 {f(origin[i])}">')
        if i == 0 and floating:
            xml += [f'{indent}  <joint name="x" type="slide" axis="1 0 0" damping="0" armature="0"/>',
                    f'{indent}  <joint name="z" type="slide" axis="0 0 1" damping="0" armature="0"/>']
        xml += [f'{indent}  <joint name="{JOINTS[i]}" type="hinge" axis="0 -1 0" damping='
                f'"{f(friction[i] if damping else 0.0)}" armature="0" frictionloss="0" stiffness="0"/>',
                f'{indent}  <inertial pos="0 0 {f(centre[i])}" mass="{f(p[MASS + k])}" '
                f'diaginertia="{f(p[INERTIA + k])} {f(p[INERTIA + k])} {f(p[INERTIA + k])}"/>',
                f'{indent}  <geom type="capsule" fromto="0 0 0 0 0 {f(end[i])}" size="0.02" '
                'contype="0" conaffinity="0" mass="0"/>']
        if i == 2:
            xml.append(f'{indent}  <site name="torso_top" pos="0 0 {f(lT)}"/>')
        if i == 4:
            xml.append(f'{indent}  <site name="swing_foot" pos="0 0 {f(lt)}"/>')
        indent += "  "
    for i in range(4, -1, -1):
        indent = indent[:-2]
        xml.append(f"{indent}</body>")
    xml += ['  </worldbody>', '  <actuator>']
    for name, gear in (("stance_hip", -1), ("swing_hip", 1), ("stance_knee", 1),
                       ("swing_knee", -1)):
        xml.append(f'    <motor name="u_{name}" joint="{name}" gear="{gear}"/>')
    xml += ['  </actuator>', '</mujoco>']
    return "\n".join(xml) + "\n"
