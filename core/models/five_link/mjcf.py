"""The biped as an MJCF model for MuJoCo: the same hinge chain, inertias and torques."""

from core.models.five_link.params import COM, FRICTION, GRAVITY, INERTIA, LENGTH, MASS
from core.models.mjcf_planar import header, number

_JOINTS = ("ankle", "stance_knee", "stance_hip", "swing_hip", "swing_knee")
_BODIES = ("stance_shank", "stance_thigh", "torso", "swing_thigh", "swing_shank")


def mjcf(p, timestep: float = 0.001) -> str:
    """MJCF text of the model with parameter vector ``p``.

    The stance foot is a hinge to the world at the origin, every joint a hinge about +y, so
    MuJoCo's qpos is our q and its qvel our q̇. Stance-side links extend along +z of their
    frames, the swing leg along −z (with all angles 0 the swing leg hangs down). Inertias are
    given explicitly (``inertiafromgeom="false"``); the capsules are for looking at only
    (no mass, no contacts). ``ctrl`` is τ1..τ4 and ``qfrc_applied`` takes w (w0 at the
    ankle); joint damping is the viscous friction μ_j, and there is no armature.
    """
    f = number
    lengths = [p[LENGTH + i] for i in range(5)]
    # offset of each body from its parent, and the direction its link extends along
    offsets = [0.0, lengths[0], lengths[1], 0.0, -lengths[3]]
    direction = [1.0, 1.0, 1.0, -1.0, -1.0]
    damping = [0.0] + [p[FRICTION + j] for j in range(4)]
    xml = header("five_link_biped", timestep, p[GRAVITY])
    indent = "    "
    for i in range(5):
        end = direction[i] * lengths[i]
        xml += [f'{indent}<body name="{_BODIES[i]}" pos="0 0 {f(offsets[i])}">',
                f'{indent}  <joint name="{_JOINTS[i]}" type="hinge" axis="0 1 0" damping='
                f'"{f(damping[i])}" armature="0" frictionloss="0" stiffness="0"/>',
                f'{indent}  <inertial pos="0 0 {f(direction[i] * p[COM + i])}" mass='
                f'"{f(p[MASS + i])}" diaginertia="{f(p[INERTIA + i])} {f(p[INERTIA + i])} '
                f'{f(p[INERTIA + i])}"/>',
                f'{indent}  <geom type="capsule" fromto="0 0 0 0 0 {f(end)}" size="0.005" '
                'contype="0" conaffinity="0" mass="0"/>']
        if i == 4:
            xml.append(f'{indent}  <site name="swing_foot" pos="0 0 {f(end)}"/>')
        indent += "  "
    for i in range(4, -1, -1):
        indent = indent[:-2]
        xml.append(f"{indent}</body>")
    xml += ['  </worldbody>', '  <actuator>']
    xml += [f'    <motor name="tau{j}" joint="{_JOINTS[j]}" gear="1"/>' for j in range(1, 5)]
    xml += ['  </actuator>', '</mujoco>']
    return "\n".join(xml) + "\n"
