"""Small types shared by tasks, morphologies and envs (a base helper: imports nothing of myomorph)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ObsTerm:
    """A named block of the observation vector: ``ObsTerm("hand_position", 3)``."""

    name: str
    size: int


__all__ = ["ObsTerm"]
