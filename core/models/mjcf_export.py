"""The models a user can get as MJCF: the DDP models (with a ``ddp`` job's ``params``) and
RABBIT (Table A.1, with the names of ``core.models.rabbit.params.DEFAULTS``). Each file is the
one the tests check against MuJoCo's dynamics."""

from __future__ import annotations

import inspect

from core.models.base import MAX_MODEL_PARAM, largest_magnitude, short

RABBIT_OPTIONS = {"floating": False, "damping": True}


def _rabbit(params: dict, floating: bool = False, damping: bool = True) -> str:
    from core.models import rabbit

    for key, value in params.items():
        try:
            too_large = largest_magnitude(value) > MAX_MODEL_PARAM
        except (TypeError, ValueError):
            raise ValueError(f"model parameter '{key}' must be a number or a list of numbers, "
                             f"got {short(value)}") from None
        if too_large:
            raise ValueError(f"model parameter '{key}' must lie within ±{MAX_MODEL_PARAM:g}")
    try:
        p = rabbit.params(**params)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bad model params for rabbit: {exc}") from None
    return rabbit.mjcf(p, floating=floating, damping=damping)


def _ddp(name: str, params: dict) -> str:
    from core.ddp.spec import MODELS, model_params
    from core.models import five_link, swing_leg

    writer = {"swing_leg": swing_leg.mjcf, "five_link": five_link.mjcf}[name]
    return writer(model_params(MODELS[name], {"model": name, "params": params}))


def names() -> list[str]:
    return ["five_link", "rabbit", "swing_leg"]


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
    return _rabbit(params or {}, **options) if name == "rabbit" else _ddp(name, params or {})


def describe() -> list[dict]:
    """Each exportable model with its parameters' defaults (and RABBIT's options)."""
    from core.ddp.spec import MODELS
    from core.models.rabbit.params import DEFAULTS

    out = []
    for name in names():
        if name == "rabbit":
            defaults, extra = dict(DEFAULTS), {"options": dict(RABBIT_OPTIONS)}
        else:
            signature = inspect.signature(MODELS[name].params).parameters
            defaults, extra = {k: v.default for k, v in signature.items()}, {}
        out.append({"name": name, "params": {k: list(v) if isinstance(v, tuple) else v
                                             for k, v in defaults.items()}, **extra})
    return out


__all__ = ["describe", "mjcf_text", "names"]
