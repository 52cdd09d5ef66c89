"""The published schema of ``results.json`` (JSON Schema draft 2020-12).

``docs/results.schema.json`` is this dictionary written out (``inhand schema`` prints it; a test
keeps the two identical). Tools that read results (plots, dashboards, a paper's tables) can
validate a file with any JSON Schema validator, e.g. ``jsonschema``.
"""

from __future__ import annotations

import json
from typing import Any

from inhand.experiments.results import SCHEMA_VERSION, STATUSES

__all__ = ["RESULTS_SCHEMA", "schema_text"]

_NUMBER_OR_NULL = {"type": ["number", "null"]}

_CRITERION: dict[str, Any] = {
    "type": "object",
    "required": ["name", "value", "bar", "comparison", "passed", "description"],
    "additionalProperties": False,
    "properties": {
        "name": {"type": "string", "minLength": 1},
        "value": {"type": ["number", "boolean", "null"]},
        "bar": {
            "oneOf": [
                {"type": ["number", "boolean"]},
                {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
            ]
        },
        "comparison": {"enum": ["<=", ">=", "==", "in"]},
        "passed": {"type": "boolean"},
        "description": {"type": "string"},
    },
}

_MANIFEST: dict[str, Any] = {
    "type": "object",
    "description": "Provenance: package version, git commit (null when unknown), command line, "
    "start and end time (ISO 8601 UTC; end null while running), host and pid, the files the run "
    "left in its folder (null while running).",
    "required": ["inhand_version", "git_commit", "command", "started_at", "ended_at"],
    "additionalProperties": False,
    "properties": {
        "inhand_version": {"type": "string"},
        "git_commit": {"type": ["string", "null"]},
        "command": {"type": "array", "items": {"type": "string"}},
        "started_at": {"type": "string", "format": "date-time"},
        "ended_at": {"type": ["string", "null"], "format": "date-time"},
        "host": {"type": "string"},
        "pid": {"type": "integer"},
        "files": {"type": ["array", "null"], "items": {"type": "string"}},
    },
}

RESULTS_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://inhand.invalid/results.schema.json",
    "title": "inhand results.json",
    "description": "One run of an inhand experiment or benchmark.",
    "type": "object",
    "required": [
        "schema_version",
        "experiment",
        "kind",
        "status",
        "failure_reason",
        "seed",
        "config",
        "object",
        "metrics",
        "criteria",
        "artifacts",
        "wall_time_s",
        "versions",
        "manifest",
    ],
    "additionalProperties": False,
    "properties": {
        "schema_version": {"const": SCHEMA_VERSION},
        "experiment": {"type": "string", "minLength": 1},
        "kind": {"enum": ["experiment", "benchmark"]},
        "status": {"enum": list(STATUSES)},
        "failure_reason": {"type": "string"},
        "seed": {"type": "integer", "minimum": 0},
        "config": {"type": "object"},
        "object": {"type": "object"},
        "metrics": {"type": "object"},
        "criteria": {"type": "array", "items": _CRITERION},
        "artifacts": {"type": "array", "items": {"type": "string"}},
        "wall_time_s": _NUMBER_OR_NULL,
        "versions": {
            "type": "object",
            "required": ["python", "inhand", "mujoco"],
            "additionalProperties": {"type": "string"},
        },
        "manifest": _MANIFEST,
    },
    "allOf": [
        {
            "if": {"properties": {"status": {"const": "ok"}}},
            "then": {
                "properties": {
                    "failure_reason": {"const": ""},
                    "criteria": {"items": {"properties": {"passed": {"const": True}}}},
                }
            },
        },
        {
            "if": {"properties": {"status": {"enum": ["failed", "error", "interrupted"]}}},
            "then": {"properties": {"failure_reason": {"minLength": 1}}},
        },
    ],
}
"""The schema; ``status`` "ok" requires every criterion passed and no failure reason."""


def schema_text() -> str:
    """The schema as the text of ``docs/results.schema.json``."""
    return json.dumps(RESULTS_SCHEMA, indent=2) + "\n"
