"""``ActuatorInfo``: ``info["actuator"]`` as a read-only mapping computed on first access."""

from __future__ import annotations

import numpy as np


class _TorqueSnapshot:
    """The one ``MjData`` field the base ``Morphology.joint_torque`` reads, as of one step."""

    __slots__ = ("qfrc_actuator",)

    def __init__(self, qfrc_actuator: np.ndarray) -> None:
        self.qfrc_actuator = qfrc_actuator


_WHOLE = slice(None)


def _read_only(self, *args, **kwargs):
    raise TypeError("info['actuator'] is read-only; copy it with dict(info['actuator'])")


class ActuatorInfo(dict):
    """``info["actuator"]``: a read-only mapping whose arrays are computed on first access.

    Building the arrays (``morphology.actuator_info``) at every step costs learners that never
    read them; this mapping keeps what they are computed from (the observation block, which is
    fresh memory, and a copy of ``data.qfrc_actuator`` taken at the step) and computes them the
    first time a key, ``len``, iteration, ``items()`` or ``dict(...)`` asks. The values are bit
    for bit those ``morphology.actuator_info(model, data, block)`` returned at that step,
    whenever they are read.

    It is a ``dict`` subclass so that code testing ``isinstance(value, dict)`` (Gymnasium's
    vector envs, which stack the arrays per key) treats it as before; C code that reads a dict's
    storage directly without calling a method sees it empty until something has asked for it.
    Mutating methods raise ``TypeError``. Used for morphologies that extend ``actuator_info``
    (the muscles) and keep ``Morphology.joint_torque`` (see ``MorphologyEnv._info``); the
    others get a plain dict, computed at the step (cheaper than deferring one array).
    """

    __slots__ = ("_args",)

    def __init__(self, morphology, model, qfrc_actuator: np.ndarray, block: np.ndarray) -> None:
        super().__init__()
        self._args = (morphology, model, qfrc_actuator, block, _WHOLE)

    @classmethod
    def _make(cls, args: tuple) -> "ActuatorInfo":
        """The env's path: ``args = (morphology, model, qfrc_actuator, obs, morph_slice)``, the
        observation and the slice of its morphology block (sliced on first access, not at the
        step), built without the Python-level ``__init__`` call."""
        info = dict.__new__(cls)
        info._args = args
        return info

    def _fill(self) -> None:
        args = self._args
        if args is not None:
            morphology, model, qfrc_actuator, obs, block = args
            dict.update(self, morphology.actuator_info(model, _TorqueSnapshot(qfrc_actuator), obs[block]))
            self._args = None

    @property
    def computed(self) -> bool:
        """Whether the arrays have been computed yet."""
        return self._args is None

    def __reduce__(self):  # pickles (e.g. through AsyncVectorEnv) as the plain dict
        self._fill()
        return dict, (dict(dict.items(self)),)

    def copy(self) -> dict:
        self._fill()
        return dict(dict.items(self))

    __hash__ = None
    __setitem__ = __delitem__ = pop = popitem = clear = update = setdefault = _read_only
    __ior__ = _read_only


def _filled(name: str):
    """``dict.<name>``, called once the arrays are computed."""
    method = getattr(dict, name)

    def call(self, *args, **kwargs):
        self._fill()
        return method(self, *args, **kwargs)

    call.__name__ = name
    return call


# every reading method computes the arrays first, then behaves as the dict's own
for _name in (
    "__getitem__",
    "__iter__",
    "__len__",
    "__contains__",
    "__eq__",
    "__ne__",
    "__repr__",
    "__or__",
    "__ror__",
    "keys",
    "values",
    "items",
    "get",
):
    setattr(ActuatorInfo, _name, _filled(_name))
