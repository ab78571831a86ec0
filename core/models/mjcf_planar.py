"""What every planar-chain MJCF writer here shares: number formatting and the model's head
(explicit inertias, RK4, vertical gravity, no contacts: the chains are pinned at a foot)."""


def number(v) -> str:
    """A float written so that MuJoCo reads back the same double."""
    return repr(float(v))


def header(model: str, timestep: float, gravity: float) -> list[str]:
    """The lines before the first body of ``<worldbody>``."""
    return [f'<mujoco model="{model}">',
            '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
            f'  <option timestep="{number(timestep)}" integrator="RK4" '
            f'gravity="0 0 {number(-gravity)}">',
            '    <flag contact="disable"/>',
            '  </option>',
            '  <worldbody>']
