"""ArmMuJoCo (2 joints): precise and fast point-reaching with RL (paper Sections 4-5)."""

from myomorph.envs.domain import Domain, TaskEntry
from myomorph.models import arm_mujoco
from myomorph.tasks import Reaching

MORPHOLOGIES = ("muscle", "torque", "pd", "lowpass-fast", "lowpass-slow")
#: Torque limit of the torque-like morphologies (N m, paper Suppl. E.4; ``tau_max=60`` is the
#: paper's second setting). The muscle pair's F_max m is about 28 N m (REFERENCE.md section 1).
TAU_MAX = 30.0
#: PD gains (shoulder, elbow), tuned by hand (``myomorph step-response``): a 0.5 rad step is
#: tracked without overshoot in either joint; the shoulder keeps a gravity offset of about
#: tau_g / kp, which the policy learns to compensate (as in the paper's Fig. 15).
PD_GAINS = {"kp": (150.0, 60.0), "kd": (30.0, 7.0)}
MORPHOLOGY_DEFAULTS = {
    "torque": {"tau_max": TAU_MAX},
    "pd": {"tau_max": TAU_MAX, **PD_GAINS},
    "lowpass-fast": {"tau_max": TAU_MAX},
    "lowpass-slow": {"tau_max": TAU_MAX},
}
#: The paper's Table 4 MPO settings for ArmMuJoCo reaching (found by its HPO); the other
#: torque-like morphologies (pd, low-pass) take the torque settings, as the paper gives none.
PAPER_MUSCLE_AGENT = {"lr_actor": 3e-4, "lr_critic": 1e-3, "lr_dual": 2e-2, "clip_actor": 4e-5, "clip_critic": 3e-5}
PAPER_TORQUE_AGENT = {"lr_actor": 1e-3, "lr_critic": 5e-3, "lr_dual": 8.2e-3, "clip_actor": 7e-6, "clip_critic": 1e-6}
#: The released code's update schedule (its arm yamls; REFERENCE.md section 7): batch 256, 1000
#: env steps between batches, 30 batch iterations: 0.03 updates per env step instead of Table 4's
#: 1 (50 iterations every 50 steps), about 30x less update cost per env step.
RELEASED_SCHEDULE = {"batch_size": 256, "steps_between_batches": 1000, "batch_iterations": 30}
#: Presets by name (``agent_preset`` of the mpo learner; the learner applies the preset's
#: MPOConfig overrides, then the spec's ``agent`` table on top): "paper" (= "paper-table") is
#: Table 4's rates with Table 4's schedule (MPOConfig's defaults); "released-code" the same rates
#: with :data:`RELEASED_SCHEDULE`. Every RL spec names the preset it uses.
_PAPER = {m: PAPER_MUSCLE_AGENT if m == "muscle" else PAPER_TORQUE_AGENT for m in MORPHOLOGIES}
AGENT_PRESETS = {
    "paper": _PAPER,
    "paper-table": _PAPER,
    "released-code": {m: {**rates, **RELEASED_SCHEDULE} for m, rates in _PAPER.items()},
}


def _reaching(variant: str, description: str) -> TaskEntry:
    return TaskEntry(
        arm_mujoco,
        Reaching,
        MORPHOLOGIES,
        1000,
        description,
        {"variant": variant},
        morphology_defaults=MORPHOLOGY_DEFAULTS,
        agent_presets=AGENT_PRESETS,
    )


DOMAIN = Domain(
    "arm_mujoco",
    {
        "ArmReachPrecise": _reaching("precise", "ArmMuJoCo precise point-reaching (RL): no early termination"),
        "ArmReachFast": _reaching("fast", "ArmMuJoCo fast point-reaching (RL): ends within 5 cm of the goal"),
    },
)
