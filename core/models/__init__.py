"""The model registry. Adding a model: a module with ``MODEL``, listed here."""

from core.models import linear, pendulum
from core.models.base import Model, ModelInstance, Param

MODELS: dict[str, Model] = {m.name: m for m in (pendulum.MODEL, linear.MODEL)}


def get_model(name: str) -> Model:
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"unknown model '{name}'; known: {sorted(MODELS)}") from None


__all__ = ["MODELS", "Model", "ModelInstance", "Param", "get_model"]
