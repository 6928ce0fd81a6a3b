"""ArmHill (2 joints, 6 Hill-type muscles): smooth reaching and the ball serve with OC and MPC."""

from myomorph.envs.domain import Domain, TaskEntry
from myomorph.models import arm_hill
from myomorph.tasks import BallHit, SmoothReach

MORPHOLOGIES = ("muscle", "torque", "pd")
#: The relaxed-posture rule of ArmHill's Hill muscles (docs/models.md, "The relaxed arm hangs"):
#: every parallel elastic element starts 0.05 l_opt beyond the muscle's fibre length at the
#: hanging posture q = 0, so that with u = 0 the arm hangs (passive joint torque there about
#: 0.1 N m instead of 37 / 10 N m; tests/test_armhill_relaxed.py).
REST_SLACK = 0.05
MUSCLE = {"rest_slack": REST_SLACK}
#: The Hill-muscle variants of the paper's Fig. 11 (Suppl. G.1): one muscle property switched off.
ABLATIONS = {
    "muscle-no-fl": {**MUSCLE, "ablate": ("fl",)},
    "muscle-no-fv": {**MUSCLE, "ablate": ("fv",)},
    "muscle-no-actdyn": {**MUSCLE, "ablate": ("activation",)},
    "muscle-const-r": {**MUSCLE, "constant_lever_arms": True},
}
#: Torque limits of ArmHill's torque, PD and pd-gains envs (shoulder, elbow; N m), matched to the
#: highest joint torques the Hill-muscle arm produced in its optimised movements, as the paper
#: did (Suppl. B.1): ``python -m myomorph.studies.tau_max`` (CMA-ES, 40 generations, c = 0.3 s,
#: seeds 1-3, both tasks), re-measured with the relaxed-posture rule (the hanging arm; issue 9):
#: peaks 19.3 / 8.4 N m in smooth reaching, 30.4 / 11.2 N m in the ball serve (seeds 1 / 2);
#: rounded up. (Before the rule, the stretched flexors' passive force added to the peaks: 46.3
#: and 22.8 N m, then TAU_MAX = (47, 23).)
TAU_MAX = (31.0, 12.0)
#: PD gains (shoulder, elbow), tuned by hand like ArmMuJoCo's: with gravity off, a 0.8 rad step is
#: tracked with at most 2 % overshoot in either joint, 90 % reached in 0.24 s (shoulder) and
#: 0.17 s (elbow) (tests/test_armhill_envs.py). The shoulder's inertia about its axis is about
#: 0.5 kg m^2 (arm straight), the elbow's 0.1 kg m^2.
PD_GAINS = {"kp": (150.0, 60.0), "kd": (17.0, 5.0)}
#: pd-gains (the OC baseline, gains as the action in [0, 1]): per joint from 0 to twice the
#: hand-tuned gains, so that the action 0.5 (where CMA-ES starts) is the tuned PD controller. The
#: paper gives no range. The morphology's own default, 300 N m/rad and 50 N m s/rad for both
#: joints, starts the elbow at 2.5x its tuned kp and 5x its kd; with it, fig4_pd_oc's medium
#: runs (40 generations, seeds 1-4) cost 192.8-291.7, and 185.6-226.5 with this range (torque:
#: 171.4-179.6); the study pd_gain_ranges compares the ranges.
PD_GAIN_RANGES = {"kp_max": tuple(2 * k for k in PD_GAINS["kp"]), "kd_max": tuple(2 * k for k in PD_GAINS["kd"])}
MORPHOLOGY_DEFAULTS = {
    "muscle": MUSCLE,
    "torque": {"tau_max": TAU_MAX},
    "pd": {"tau_max": TAU_MAX, **PD_GAINS},
    "pd-gains": {"tau_max": TAU_MAX, **PD_GAIN_RANGES},
    **ABLATIONS,
}
#: On ArmHill, "muscle" (and each ablation) is the detailed Hill-type muscle along the six tendons.
MORPHOLOGY_OVERRIDES = {"muscle": "hill", **{name: "hill" for name in ABLATIONS}}


def _family(task, morphologies, description) -> TaskEntry:
    return TaskEntry(
        arm_hill,
        task,
        morphologies,
        task.max_episode_steps,
        description,
        morphology_defaults=MORPHOLOGY_DEFAULTS,
        morphology_overrides=MORPHOLOGY_OVERRIDES,
    )


DOMAIN = Domain(
    "arm_hill",
    {
        # pd-gains: PD toward the 90/90 deg target with the gains as the action (Suppl. F.2)
        "ArmHillSmoothReach": _family(
            SmoothReach,
            (*MORPHOLOGIES, "pd-gains", *ABLATIONS),
            "six-muscle arm (ArmHill) smooth point-reaching to 90/90 deg in 0.9 s (OC/MPC)",
        ),
        "ArmHillBallHit": _family(
            BallHit,
            MORPHOLOGIES,
            "six-muscle arm (ArmHill) high-velocity ball serve: hit a falling 250 g ball downward (OC/MPC)",
        ),
    },
)
