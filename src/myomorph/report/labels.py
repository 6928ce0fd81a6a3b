"""How a grid value reads on a figure or in a table: ``0.3``, ``muscle``, and a table value
(``morphology_kwargs``, ``env_kwargs``) as ``key value`` pairs with per-joint lists as
``a/b``, e.g. ``kp_max 300/120 kd_max 34/10`` instead of a Python dict."""

from __future__ import annotations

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
