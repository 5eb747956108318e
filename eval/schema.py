"""The documented layout of ``leaderboard.json`` (JSON Schema, draft 2020-12).

``{"manifest": {...}, "rows": [{"agent", "env_id", "kind", "sanity", "score", "score_ci", "scenarios_scored",
"scenarios": {name: {...}}, "frequency": {...}}], "resolved": {key: [{"better", "worse", "ratio",
"ratio_ci", "resolved"}]}, "learned_vs_classical": {key: {"learned", "classical", "ratio", "ratio_ci",
"resolved"}}, "rare_events": {"bound", "scenarios": {name: {"published", "fresh", "holds"}}}}``.
``kind`` is one of :data:`eval.registry.KINDS` or ``"unspecified"``; ``sanity`` is ``kind == "sanity"``.
A row may add ``"fresh"``: its scores on the fresh seeds (:mod:`eval.fresh`), overall and per scenario,
and the manifest's ``"fresh_seeds"`` records their draw (``null`` when none ran). A scenario entry is either
``{"status": "n/a", "reason": str, "score": null, "score_ci": null}`` or ``{"status": "ok",
"version", "score", "score_ci", "episodes", "fall_rate", "J": {mean, std, worst, cvar, ci_low,
ci_high, n} and the same aggregate for every other metric of :data:`eval.metrics.METRIC_NAMES`,
"conditions": {condition: {"score" (the condition's cost ratio), ...}}, "episodes_detail": [per-episode rows with their seed]}``.
A row may add ``"adaptation"`` (MRAC's adaptation gain), ``"seeds"`` (a multi-seed recipe's spread, :mod:`eval.seeds`)
and ``"training"`` (a learned agent's env steps and CPU minutes, :func:`agents.budget.training_budget`).
Numbers that do not exist (a metric undefined for a scenario, an unstable loop's norm) are ``null``.
"""

from __future__ import annotations

from typing import Any

from eval.metrics import METRIC_NAMES
from eval.registry import ENV_IDS, KINDS, UNSPECIFIED

__all__ = ["LEADERBOARD_SCHEMA"]

_NUM = {"type": ["number", "null"]}
_CI = {"type": ["array", "null"], "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
_OTHER_METRICS = [m for m in METRIC_NAMES if m not in ("fell", "J")]
_SCORE = {"type": ["number", "null"], "exclusiveMinimum": 0}
_FRESH: dict[str, Any] = {
    "type": "object",
    "description": "the row's scores on the fresh seeds drawn at run time (eval.fresh)",
    "required": ["score", "score_ci", "scenarios"],
    "properties": {
        "score": _SCORE,
        "score_ci": _CI,
        "scenarios": {
            "type": "object",
            "additionalProperties": {
                "type": "object",
                "required": ["score", "score_ci", "episodes", "fall_rate"],
                "properties": {"score": _SCORE, "score_ci": _CI, "episodes": {"type": "integer", "minimum": 1}},
            },
        },
    },
}
_PRECISION_ENTRY: dict[str, Any] = {
    "type": "object",
    "required": ["episodes_per_condition", "episodes", "fall_rate", "half_width"],
    "properties": {"half_width": {"type": "number", "minimum": 0}, "fall_rate": {"type": "number"}},
}

_OK_SCENARIO: dict[str, Any] = {
    "type": "object",
    "required": [
        "status",
        "version",
        "score",
        "score_ci",
        "episodes",
        "fall_rate",
        "J",
        *_OTHER_METRICS,
        "conditions",
        "episodes_detail",
    ],
    "properties": {
        "status": {"const": "ok"},
        "version": {"type": "integer", "minimum": 1},
        "score": {"type": ["number", "null"], "exclusiveMinimum": 0},
        "score_ci": _CI,
        "episodes": {"type": "integer", "minimum": 1},
        "fall_rate": {"type": "number", "minimum": 0, "maximum": 1},
        "J": {
            "type": "object",
            "required": ["mean", "std", "worst", "cvar", "ci_low", "ci_high", "n"],
            "properties": {k: _NUM for k in ("mean", "std", "worst", "cvar", "ci_low", "ci_high", "n")},
        },
        **{
            m: {
                "type": "object",
                "required": ["mean", "std", "worst", "cvar", "ci_low", "ci_high", "n"],
                "properties": {k: _NUM for k in ("mean", "std", "worst", "cvar", "ci_low", "ci_high", "n")},
            }
            for m in _OTHER_METRICS
        },
        "conditions": {
            "type": "object",
            "additionalProperties": {"type": "object", "required": ["rider_mass", "J", "score"]},
        },
        "episodes_detail": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "required": ["seed", "condition", "rider_mass", "in_training_range", *METRIC_NAMES],
                "properties": {
                    "seed": {"type": "integer", "minimum": 0},
                    "fell": {"type": "boolean"},
                    "J": {"type": "number", "exclusiveMinimum": 0},
                },
            },
        },
    },
}
_NA_SCENARIO: dict[str, Any] = {
    "type": "object",
    "required": ["status", "reason", "score", "score_ci"],
    "properties": {"status": {"const": "n/a"}, "reason": {"type": "string"}, "score": {"type": "null"}},
}

#: JSON Schema of ``leaderboard.json``.
LEADERBOARD_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "segway-gym leaderboard",
    "type": "object",
    "required": ["manifest", "rows", "resolved", "learned_vs_classical", "rare_events"],
    "additionalProperties": False,
    "properties": {
        "manifest": {
            "type": "object",
            "required": [
                "generated_utc",
                "reference_agent",
                "envs",
                "params",
                "mass_grid_kg",
                "training_range_kg",
                "fall_cost_rate_per_s",
                "bootstrap",
                "scenarios",
                "agents",
                "packages",
                "git",
                "machine",
                "limits",
                "wall_time_s",
                "fresh_seeds",
            ],
            "properties": {
                "fresh_seeds": {
                    "type": ["object", "null"],
                    "required": ["entropy", "source", "seed_min", "scenarios"],
                    "properties": {"entropy": {"type": "integer", "minimum": 0}},
                },
                "envs": {
                    "type": "object",
                    "additionalProperties": {"type": "object", "required": ["version", "dt_s", "cost_weights"]},
                },
                "scenarios": {
                    "type": "array",
                    "items": {"type": "object", "required": ["name", "version", "episodes"]},
                },
                "mass_grid_kg": {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0}},
                "limits": {"type": "array", "items": {"type": "string"}, "minItems": 1},
            },
        },
        "rows": {
            "type": "array",
            "items": {
                "type": "object",
                "required": [
                    "agent",
                    "env_id",
                    "kind",
                    "sanity",
                    "score",
                    "score_ci",
                    "scenarios_scored",
                    "scenarios",
                    "frequency",
                ],
                "properties": {
                    "agent": {"type": "string"},
                    "kind": {"enum": [*KINDS, UNSPECIFIED]},
                    "sanity": {"type": "boolean"},
                    "fresh": _FRESH,
                    "env_id": {"enum": list(ENV_IDS)},
                    "score": _SCORE,
                    "score_ci": _CI,
                    "scenarios_scored": {"type": "integer", "minimum": 0},
                    "scenarios": {"type": "object", "additionalProperties": {"oneOf": [_OK_SCENARIO, _NA_SCENARIO]}},
                    "seeds": {
                        "type": "object",
                        "description": "a multi-seed recipe's other seeds, scored on the same episodes (eval.seeds)",
                        "required": ["shipped", "n_seeds", "scenarios", "seeds", "iqm", "iqm_ci", "range"],
                        "properties": {"n_seeds": {"type": "integer", "minimum": 2}, "iqm_ci": _CI, "range": _CI},
                    },
                    "training": {
                        "type": "object",
                        "description": "a learned agent's training budget (agents.budget.training_budget)",
                        "required": ["env_steps"],
                        "properties": {"env_steps": {"type": "number", "exclusiveMinimum": 0}},
                    },
                    "frequency": {
                        "type": "object",
                        "required": ["source"],
                        "properties": {
                            "masses": {
                                "type": "array",
                                "items": {
                                    "type": "object",
                                    "required": ["rider_mass", "in_training_range", "stable", "hinf_x", "hinf_theta"],
                                },
                            }
                        },
                    },
                },
            },
        },
        "resolved": {
            "type": "object",
            "description": "per key ('overall' or a scenario): paired comparisons of agents adjacent in score order",
            "additionalProperties": {
                "type": "array",
                "items": {
                    "type": "object",
                    "required": ["better", "worse", "ratio", "ratio_ci", "resolved"],
                    "properties": {"ratio_ci": _CI, "resolved": {"type": "boolean"}},
                },
            },
        },
        "learned_vs_classical": {
            "type": "object",
            "description": "per key ('overall' or a scenario): the best learned row against the best classical row",
            "additionalProperties": {
                "type": "object",
                "required": ["learned", "classical", "ratio", "ratio_ci", "resolved"],
                "properties": {"ratio_ci": _CI, "resolved": {"type": "boolean"}},
            },
        },
        "rare_events": {
            "type": "object",
            "description": "the normaliser's relative 95 % half-width per scenario (eval.rare)",
            "required": ["bound", "scenarios"],
            "properties": {
                "scenarios": {
                    "type": "object",
                    "additionalProperties": {
                        "type": "object",
                        "required": ["published", "holds"],
                        "properties": {
                            "published": _PRECISION_ENTRY,
                            "fresh": _PRECISION_ENTRY,
                            "holds": {"type": "boolean"},
                        },
                    },
                }
            },
        },
    },
}
