"""Test helper: a Hill muscle that records its coupling quantities at every force update."""

from myomorph.morphologies.hill import HillMuscle


class RecordingHillMuscle(HillMuscle):
    """Records (l_MTC, dl_MTC, gamma, l_CE, F_MTU) of the first muscle batch row at every force update."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.log = []

    def update_forces(self, model, data):
        super().update_forces(model, data)
        self.log.append((self._W[1, 0].copy(), self._W[2, 0].copy(), *self.state, self._W[3, 0].copy()))
