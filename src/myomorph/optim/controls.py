"""Open-loop control parametrisation: knots every ``c`` seconds, held or interpolated.

An optimiser searches x in [0, 1]^(n_knots x n_act): one value per knot and actuator, in units
normalised to the morphology's action range (u = low + x (high - low)), so sigma means the same
for a muscle ([0, 1]) and a torque command ([-1, 1]). ``interpolation="hold"`` (default) keeps
each knot's value for ``c`` seconds (piecewise constant, the triphasic pattern of c = 0.3 s over
a 0.9 s movement is three blocks); ``"linear"`` places knots at 0, c, 2c, ... and interpolates
linearly between them (one more knot than "hold").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from myomorph.optim.config import INTERPOLATIONS, OCConfig


@dataclass(frozen=True)
class KnotControls:
    """Map normalised knot values to control sequences at the control step.

    Args:
        low, high: the action bounds (per actuator).
        duration: the movement duration in s.
        c: the knot spacing (temporal control resolution) in s.
        control_dt: the control step (the env's ``dt``) in s.
        interpolation: ``"hold"`` or ``"linear"``.
    """

    low: np.ndarray
    high: np.ndarray
    duration: float
    c: float
    control_dt: float
    interpolation: str = OCConfig.interpolation

    def __post_init__(self) -> None:
        for name in ("duration", "c", "control_dt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if self.c < self.control_dt - 1e-12:
            raise ValueError(f"control resolution c={self.c} is finer than the control step {self.control_dt}")
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"unknown interpolation {self.interpolation!r}; choose one of {INTERPOLATIONS}")

    @property
    def steps(self) -> int:
        """Control steps in the movement."""
        return int(round(self.duration / self.control_dt))

    @property
    def n_act(self) -> int:
        return int(np.size(self.low))

    @property
    def n_knots(self) -> int:
        blocks = int(np.ceil(self.duration / self.c - 1e-9))
        return blocks + (self.interpolation == "linear")

    @property
    def dim(self) -> int:
        """Number of decision variables."""
        return self.n_knots * self.n_act

    def controls(self, x: np.ndarray) -> np.ndarray:
        """Controls (P, steps, n_act) for a population x of shape (P, dim) (or one x of (dim,))."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if x.shape[1] != self.dim:
            raise ValueError(f"x has {x.shape[1]} values per candidate, expected {self.dim}")
        knots = np.clip(x, 0.0, 1.0).reshape(len(x), self.n_knots, self.n_act)
        t = np.arange(self.steps) * self.control_dt  # the time at which each control step starts
        if self.interpolation == "hold":
            idx = np.minimum((t / self.c + 1e-9).astype(int), self.n_knots - 1)
            norm = knots[:, idx]
        else:
            pos = np.minimum(t / self.c, self.n_knots - 1)
            lo = np.minimum(pos.astype(int), self.n_knots - 2)
            w = (pos - lo)[None, :, None]
            norm = (1 - w) * knots[:, lo] + w * knots[:, lo + 1]
        return self.low + norm * (self.high - self.low)

    def normalise(self, action: np.ndarray) -> np.ndarray:
        """The x that holds one action over the whole movement."""
        x = (np.asarray(action, float) - self.low) / (self.high - self.low)
        return np.tile(x, self.n_knots)
