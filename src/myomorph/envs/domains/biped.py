"""The planar Biped (7 controlled hinges): periodic hopping with RL (paper Suppl. D, Fig. 3, 10, 12).

Env ids ``myomorph/BipedHop-<morphology>-v0`` with morphology ``muscle``, ``torque``, ``pd``,
``lowpass-fast`` and ``lowpass-slow``; 1000 control steps (10 s) per episode for every
morphology (the released code registered 500 for torque; the paper says 1000 for both).

Action layout: the left leg's commands copy the right leg's (``symmetric=True`` on every
morphology), so the action is the independent part only, lumbar + right leg:

* muscle (8 values in [0, 1]): ``lumbar_neg, lumbar_pos, hip_r_neg, hip_r_pos, knee_r_neg,
  knee_r_pos, ankle_r_neg, ankle_r_pos`` (``_neg`` pulls the joint toward negative angles);
* torque, pd, lowpass-* (4 values in [-1, 1]): ``lumbar, hip_r, knee_r, ankle_r`` (torque
  command, PD target scaled to the joint range, or low-pass filter input).

Observation: the controlled joints' angles and velocities (all 7), the morphology's terms (for
all 14 muscles or 7 motors) and the hopping task's terms (:mod:`myomorph.tasks.hopping`).

Muscle choices (REFERENCE.md section 7, released code): F_max 5000 N, vmax 1.0, phi +-1.57, eps
0.001 also in the numerator (m = +0.095829 / -0.095890, F_max m = 479 N m). ``actearly`` stays
off: the paper states an activation time constant of 10 ms, which MuJoCo's filter dynamics
integrates as written (here by RK4); the released code's 4x-per-RK4-step update (an effective
2.5 ms) was a side effect of its force callback, not a stated model choice, and actearly would not
reproduce it either (it only removes the one-physics-step, 2 ms, lag of force behind activation).
"""

from myomorph.envs.domain import Domain, TaskEntry
from myomorph.models.biped import biped
from myomorph.tasks.hopping import Hopping

MORPHOLOGIES = ("muscle", "torque", "pd", "lowpass-fast", "lowpass-slow")
#: Torque limit of the torque-like morphologies (N m, the released torque_biped.xml's gear).
TAU_MAX = 600.0
#: The muscle pair as released for the Biped (REFERENCE.md section 7).
MUSCLE = {"f_max": 5000.0, "vmax": 1.0, "phi_min": -1.57, "phi_max": 1.57, "eps_numerator": True}
#: PD gains (lumbar, hip, knee, ankle per side), tuned by a step-response check with the pelvis
#: held 0.6 m up in the air (``python -m myomorph.studies.biped_pd``): a 0.3 rad target step of
#: one joint (knee: -0.3) reaches 90 % in 0.19 s (lumbar), 0.15 s (hip), 0.14 s (knee), 0.12 s
#: (ankle) with at most 5 % overshoot; the heavy torso sags 0.014 rad under gravity; the lumbar
#: and hip briefly use up to the 600 N m limit, knee and ankle stay below 330 and 150 N m
#: (tests/test_biped_envs.py). Targets are the action scaled to each joint's range.
PD_GAINS = {
    "kp": (3000.0, 2000.0, 1200.0, 500.0, 2000.0, 1200.0, 500.0),
    "kd": (300.0, 150.0, 80.0, 30.0, 150.0, 80.0, 30.0),
}
MORPHOLOGY_DEFAULTS = {
    "muscle": {**MUSCLE, "symmetric": True},
    "torque": {"tau_max": TAU_MAX, "symmetric": True},
    "pd": {"tau_max": TAU_MAX, **PD_GAINS, "symmetric": True},
    "lowpass-fast": {"tau_max": TAU_MAX, "symmetric": True},
    "lowpass-slow": {"tau_max": TAU_MAX, "symmetric": True},
}

#: MPO settings shared by the hopping presets (paper Table 4 and the released yaml): n-step 3,
#: 20 parallel x 10 sequential envs (MPOConfig's defaults) and the return normaliser.
_HOPPING_COMMON = {"return_normalizer": True}
#: "released-code": the released configs/biped_*_hopping.yaml: batch 256, 1000 env steps between
#: update blocks of 30 batches (0.03 updates per env step), lr 3e-4 / 3e-4 / 1e-2, no clipping.
RELEASED_CODE_AGENT = {
    **_HOPPING_COMMON,
    "batch_size": 256,
    "steps_between_batches": 1000,
    "batch_iterations": 30,
    "lr_actor": 3e-4,
    "lr_critic": 3e-4,
    "lr_dual": 1e-2,
    "clip_actor": 0.0,
    "clip_critic": 0.0,
}
#: "paper-table": paper Table 4's hopping column on its common settings: batch 256, 50 env steps
#: between blocks of 50 batches (1 update per env step), lr 3e-4 / 3e-4 / 1e-2, no clipping.
PAPER_TABLE_AGENT = {
    **_HOPPING_COMMON,
    "batch_size": 256,
    "steps_between_batches": 50,
    "batch_iterations": 50,
    "lr_actor": 3e-4,
    "lr_critic": 3e-4,
    "lr_dual": 1e-2,
    "clip_actor": 0.0,
    "clip_critic": 0.0,
}
#: "perturbation": Table 4's "hopping perturbation" learning rates and clips (the policies of
#: Fig. 10) on the released-code schedule (Table 4 gives rates, not a schedule, for that column);
#: the torque-like morphologies take the torque rates.
PERTURBATION_MUSCLE = {"lr_actor": 9e-4, "lr_critic": 3e-3, "lr_dual": 1e-2, "clip_actor": 1e-5, "clip_critic": 3e-7}
PERTURBATION_TORQUE = {"lr_actor": 1e-3, "lr_critic": 7e-4, "lr_dual": 2e-2, "clip_actor": 2e-5, "clip_critic": 1e-6}
AGENT_PRESETS = {
    "released-code": {m: dict(RELEASED_CODE_AGENT) for m in MORPHOLOGIES},
    "paper-table": {m: dict(PAPER_TABLE_AGENT) for m in MORPHOLOGIES},
    "perturbation": {
        m: {**RELEASED_CODE_AGENT, **(PERTURBATION_MUSCLE if m == "muscle" else PERTURBATION_TORQUE)}
        for m in MORPHOLOGIES
    },
}

DOMAIN = Domain(
    "biped",
    {
        "BipedHop": TaskEntry(
            biped,
            Hopping,
            MORPHOLOGIES,
            1000,
            "planar Biped periodic hopping (RL): COM vertical velocity reward, falls end the episode; "
            "symmetric legs, action = lumbar + right leg",
            morphology_defaults=MORPHOLOGY_DEFAULTS,
            agent_presets=AGENT_PRESETS,
        ),
    },
)
