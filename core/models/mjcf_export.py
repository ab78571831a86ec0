"""The models a user can get as MJCF: the DDP models (with a ``ddp`` job's ``params``) and
RABBIT (Table A.1, with the names of ``core.models.rabbit.params.DEFAULTS``). Each file is the
one the tests check against MuJoCo's dynamics."""

from __future__ import annotations

from core.ddp.spec import MODELS, model_params, param_defaults
from core.models import five_link, rabbit, swing_leg
from core.models.base import check_params, short
from core.models.rabbit.params import DEFAULTS as RABBIT_DEFAULTS

DDP_WRITERS = {"five_link": five_link.mjcf, "swing_leg": swing_leg.mjcf}
RABBIT_OPTIONS = {"floating": False, "damping": True}


def _rabbit(params: dict, floating: bool = False, damping: bool = True) -> str:
    check_params("rabbit", params, RABBIT_DEFAULTS)
    try:
        p = rabbit.params(**params)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bad model params for rabbit: {exc}") from None
    return rabbit.mjcf(p, floating=floating, damping=damping)


def names() -> list[str]:
    return sorted([*DDP_WRITERS, "rabbit"])


def mjcf_text(name: str, params: dict | None = None, **options) -> str:
    """MJCF text of model ``name`` with ``params`` over its defaults; ValueError naming what is
    wrong (KeyError for an unknown model). RABBIT takes the options ``floating`` (slide joints
    in x and z before the foot: the 7-DOF model) and ``damping`` (its viscous friction as joint
    damping; the Coulomb friction is never written)."""
    if name not in names():
        raise KeyError(f"no MJCF for model {name!r}; known: {names()}")
    if not isinstance(params or {}, dict):
        raise ValueError(f"'params' must be an object of parameter names, got {short(params)}")
    unknown = sorted(set(options) - (set(RABBIT_OPTIONS) if name == "rabbit" else set()))
    if unknown:
        raise ValueError(f"model {name} takes no option(s) {unknown}")
    if name == "rabbit":
        return _rabbit(params or {}, **options)
    return DDP_WRITERS[name](model_params(MODELS[name], {"model": name, "params": params or {}}))


def describe() -> list[dict]:
    """Each exportable model with its parameters' defaults (and RABBIT's options)."""
    out = []
    for name in names():
        rabbit_model = name == "rabbit"
        defaults = dict(RABBIT_DEFAULTS) if rabbit_model else param_defaults(MODELS[name])
        out.append({"name": name, "params": {k: list(v) if isinstance(v, tuple) else v
                                             for k, v in defaults.items()},
                    **({"options": dict(RABBIT_OPTIONS)} if rabbit_model else {})})
    return out


__all__ = ["describe", "mjcf_text", "names"]
