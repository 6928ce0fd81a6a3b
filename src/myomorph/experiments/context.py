"""``RunContext`` (moved to ``myomorph.rundir.context``; this name keeps working)."""

from myomorph.rundir.context import RunContext, seed_sequence  # noqa: F401

__all__ = ["RunContext", "seed_sequence"]
