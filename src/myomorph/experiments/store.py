"""The run store (moved to ``myomorph.rundir.store``; this name keeps working)."""

from myomorph.rundir.store import *  # noqa: F401,F403
from myomorph.rundir.store import __all__  # noqa: F401
