"""GET /v1/models and GET /v1/experiments: what can be solved, with parameters and defaults;
GET /v1/models/{name}/mjcf: a model written out as MJCF."""

from __future__ import annotations

import json

from fastapi import APIRouter, HTTPException, Query
from fastapi.responses import Response

router = APIRouter(tags=["catalogue"])


@router.get("/v1/models")
def list_models() -> dict:
    """The DP models (``models``), the ``ddp`` job's (``ddp_models``) and those that can be
    written out as MJCF (``mjcf_models``)."""
    from core.ddp.spec import describe_models
    from core.models import MODELS, mjcf_export
    return {"models": [model.describe() for model in MODELS.values()],
            "ddp_models": describe_models(), "mjcf_models": mjcf_export.describe()}


@router.get("/v1/models/{name}/mjcf", response_class=Response,
            responses={200: {"content": {"application/xml": {}}}})
def model_mjcf(name: str,
               params: str | None = Query(None, description="JSON object of model parameters "
                                          "over the defaults, as a ddp job's 'params'"),
               floating: bool | None = Query(None, description="rabbit: slide joints x, z "
                                             "before the foot (the 7-DOF model)"),
               damping: bool | None = Query(None, description="rabbit: viscous friction as "
                                            "joint damping (default true)")):
    from core.models import mjcf_export

    options = {k: v for k, v in (("floating", floating), ("damping", damping)) if v is not None}
    try:
        given = json.loads(params) if params is not None else None
    except json.JSONDecodeError as exc:
        raise HTTPException(422, f"params: not JSON ({exc})") from None
    except ValueError:                 # an integer of more digits than Python converts
        raise HTTPException(422, "params: a number too long to read") from None
    try:
        text = mjcf_export.mjcf_text(name, given, **options)
    except KeyError as exc:
        raise HTTPException(404, exc.args[0]) from None
    except ValueError as exc:
        raise HTTPException(422, str(exc)) from None
    return Response(text, media_type="application/xml",
                    headers={"Content-Disposition": f'inline; filename="{name}.xml"'})


@router.get("/v1/experiments")
def list_experiments() -> dict:
    from core.experiments import EXPERIMENTS
    return {"experiments": [experiment.describe() for experiment in EXPERIMENTS.values()]}
