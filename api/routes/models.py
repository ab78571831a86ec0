"""GET /v1/models and GET /v1/experiments: what can be solved, with parameters and defaults."""

from __future__ import annotations

from fastapi import APIRouter

router = APIRouter(tags=["catalogue"])


@router.get("/v1/models")
def list_models() -> dict:
    from core.models import MODELS
    return {"models": [model.describe() for model in MODELS.values()]}


@router.get("/v1/experiments")
def list_experiments() -> dict:
    from core.experiments import EXPERIMENTS
    return {"experiments": [experiment.describe() for experiment in EXPERIMENTS.values()]}
