"""JSON schemas generated from the parameter definitions (``isfaa.params.COMMON`` and every
registered scene's ``params``), so the CLI (``isfaa schema``) and the campaign workflow
validate against the same source and cannot drift.

``parameter_schema()``  one object schema per scene: the keys a run file may set
``campaign_schema()``   a campaign file: groups (scene, fixed, sweep, integrators), threads,
                        resources; scene-specific keys checked through the scene's schema
"""
from __future__ import annotations

from typing import Any

from ..params import COMMON, Param

DIALECT = "https://json-schema.org/draft/2020-12/schema"
JSON_TYPES = {int: "integer", float: "number", str: "string", bool: "boolean"}


def param_schema(p: Param) -> dict[str, Any]:
    """JSON schema of one parameter's value."""
    kind = JSON_TYPES[p.kind]
    out: dict[str, Any] = {"type": [kind, "null"] if p.optional else kind,
                           "description": p.doc + (f" [{p.unit}]" if p.unit else ""),
                           "default": p.default}
    if p.choices is not None:
        out["enum"] = list(p.choices) + ([None] if p.optional else [])
    if p.positive:
        out["exclusiveMinimum"] = 0
    if p.minimum is not None:
        out["minimum"] = p.minimum
    if p.maximum is not None:
        out["maximum"] = p.maximum
    return out


def _scenes(scenes):
    if scenes is None:
        from ..scenes import available_scenes

        scenes = available_scenes()
    return dict(sorted(scenes.items()))


def scene_parameters(scene) -> dict[str, Param]:
    return {**COMMON, **scene.params}


def parameter_schema(scenes=None) -> dict[str, Any]:
    """Schema of run parameters: ``$defs/<scene>`` is the object a run file of that scene
    may hold (unknown keys rejected); the root accepts any one of them."""
    defs = {name: {"type": "object", "title": f"parameters of scene '{name}'",
                   "description": scene.description, "additionalProperties": False,
                   "properties": {k: param_schema(p) for k, p in scene_parameters(scene).items()}}
            for name, scene in _scenes(scenes).items()}
    return {"$schema": DIALECT, "title": "isfaa run parameters",
            "anyOf": [{"$ref": f"#/$defs/{name}"} for name in defs], "$defs": defs}


def _sweep_schema(params_def: dict[str, Any]) -> dict[str, Any]:
    """Sweep axes of a scene: parameter -> non-empty list of distinct values."""
    return {"type": "object", "additionalProperties": False,
            "properties": {k: {"type": "array", "minItems": 1, "uniqueItems": True, "items": s}
                           for k, s in params_def["properties"].items()}}


RESOURCES = {
    "type": "object", "additionalProperties": False,
    "description": "per job: mem_mb = mem_mb + mem_mb_per_particle N, runtime [min] likewise",
    "properties": {k: {"type": "number", "minimum": 0}
                   for k in ("mem_mb", "mem_mb_per_particle", "runtime", "runtime_per_particle")},
}
NAME = {"type": "string", "pattern": "^[A-Za-z0-9_.-]+$"}
COMMON_INTEGRATOR = {"enum": list(COMMON["integrator"].choices)}


def campaign_schema(scenes=None) -> dict[str, Any]:
    """Schema of a campaign file (``campaigns/NAME.yaml``)."""
    params = parameter_schema(scenes)["$defs"]
    per_scene = [
        {"if": {"properties": {"scene": {"const": name}}, "required": ["scene"]},
         "then": {"properties": {
             "fixed": {"$ref": f"#/$defs/parameters/{name}"},
             "sweep": {"$ref": f"#/$defs/sweeps/{name}"},
             "integrators": {"items": {"properties": {"fixed": {"$ref": f"#/$defs/parameters/{name}"},
                                                      "sweep": {"$ref": f"#/$defs/sweeps/{name}"}}}}}}}
        for name in params]
    variant = {
        "type": "object", "additionalProperties": False, "required": ["integrator"],
        "description": "one integrator set-up; its sweep is crossed with the group's",
        "properties": {"integrator": COMMON_INTEGRATOR, "fixed": {"type": "object"},
                       "sweep": {"type": "object"}},
    }
    group = {
        "type": "object", "additionalProperties": False, "required": ["scene", "integrators"],
        "properties": {
            "scene": {"enum": list(params)},
            "name": NAME,
            "description": {"type": "string"},
            "fixed": {"type": "object"},
            "sweep": {"type": "object"},
            "integrators": {"type": "array", "minItems": 1, "items": variant},
            "threads": {"type": "integer", "minimum": 1},
            "resources": RESOURCES,
        },
        "allOf": per_scene,
    }
    return {
        "$schema": DIALECT, "title": "isfaa campaign",
        "type": "object", "additionalProperties": False, "required": ["groups"],
        "properties": {
            "description": {"type": "string"},
            "threads": {"type": "integer", "minimum": 1, "description": "threads per run (default 1)"},
            "resources": RESOURCES,
            "groups": {"type": "array", "minItems": 1, "items": group},
        },
        "$defs": {"parameters": params, "sweeps": {k: _sweep_schema(v) for k, v in params.items()}},
    }


class CampaignError(ValueError):
    """A campaign file is not valid; the message names the offending key."""


def error_path(err) -> str:
    """'groups[0].fixed.nx' for a jsonschema error."""
    out = ""
    for part in err.absolute_path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def check(data: Any, schema: dict[str, Any], what: str = "campaign") -> None:
    """Raise CampaignError naming the key of the most relevant schema violation."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(schema)
    err = jsonschema.exceptions.best_match(validator.iter_errors(data))
    if err is not None:
        raise CampaignError(f"{what}: {error_path(err)}: {err.message}")
