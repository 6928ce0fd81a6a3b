"""How a grid value reads on a figure or in a table: ``0.3``, ``muscle``, and a table value
(``morphology_kwargs``, ``env_kwargs``) as ``key value`` pairs with per-joint lists as
``a/b``, e.g. ``kp_max 300/120 kd_max 34/10`` instead of a Python dict."""

from __future__ import annotations

import json
from typing import Any


def value_text(value: Any) -> str:
    """``value`` as it reads on a figure (module docstring)."""
    if isinstance(value, dict):
        return " ".join(f"{k} {value_text(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return "/".join(value_text(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return f"{value}"


def setting_text(key: str, value: Any) -> str:
    """One grid setting, ``key=value`` (``value_text``)."""
    return f"{key}={value_text(value)}"


def distinct_texts(values: list) -> list[str]:
    """How each of several grid values reads beside the others (a figure's legend).

    Table values read by the keys in which they differ, so that one setting changed in an
    ``agent`` table is what the legend shows (``target_precision bfloat16`` against
    ``target_precision default``, where ``default`` marks a key the table leaves out); other
    values, and tables that do not differ, read as ``value_text``.
    """
    if len(values) > 1 and all(isinstance(v, dict) for v in values):
        keys = [k for k in dict.fromkeys(k for v in values for k in v) if len({_key_text(v, k) for v in values}) > 1]
        if keys:
            return [" ".join(f"{k} {value_text(v[k]) if k in v else 'default'}" for k in keys) for v in values]
    return [value_text(v) for v in values]


def _key_text(table: dict, key: str) -> str:
    return json.dumps(table[key], sort_keys=True) if key in table else "\0missing"
