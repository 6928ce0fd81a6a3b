"""FullBody (3D, 8 controlled hinges, 20 Hill-type muscles): squatting and jumping with OC and MPC.

Leg commands are symmetric for every morphology (the left leg takes the right leg's command,
``BodyModel.mirror``): the muscle action is 12 stimulations (8 right-leg muscles, 2 lumbar,
2 cervical), the torque action 5 commands (right ankle, knee, hip, lumbar, cervical).
"""

from myomorph.envs.domain import Domain, TaskEntry
import importlib
from myomorph.tasks.jump import FullBodyJump
from myomorph.tasks.squat import FullBodySquat

fb = importlib.import_module("myomorph.models.full_body")  # the module (myomorph.models exports the function)

MORPHOLOGIES = ("muscle", "torque")
#: Torque limits per controlled joint (N m, action order: ankle, knee, hip per side, lumbar,
#: cervical), matched to the largest joint torques the Hill-muscle body produced in its
#: optimised squats and jumps, as the paper did (Suppl. B.1), at a small budget:
#: ``python -m myomorph.studies.full_body_tau_max --generations 8 --seeds 1 --workers 2``
#: (CMA-ES, population 36, 8 generations, c = 0.15 s) printed
#:
#:     task           seed   cost    ankle_r    knee_r     hip_r   ankle_l    knee_l     hip_l    lumbar  cervical
#:     FullBodySquat     1  150.79      64.3      20.5      20.1      64.3      20.5      20.2      43.5      13.7
#:     FullBodyJump      1   -1.02      94.3     121.5      44.6      94.4     121.5      44.6     132.5      25.2
#:
#: the peaks all in the jump; rounded up. A longer optimisation may use more (rerun and update).
TAU_MAX = (95.0, 122.0, 45.0, 95.0, 122.0, 45.0, 133.0, 26.0)
MUSCLE = {"symmetric": True, "params": fb.hill_params()}
#: The Hill-muscle variants of the paper's Fig. 11 (Suppl. G.1), on the squat.
ABLATIONS = {
    "muscle-no-fl": {**MUSCLE, "ablate": ("fl",)},
    "muscle-no-fv": {**MUSCLE, "ablate": ("fv",)},
    "muscle-no-actdyn": {**MUSCLE, "ablate": ("activation",)},
    "muscle-const-r": {**MUSCLE, "constant_lever_arms": True},
}
MORPHOLOGY_DEFAULTS = {"muscle": MUSCLE, "torque": {"tau_max": TAU_MAX, "symmetric": True}, **ABLATIONS}
#: "muscle" (and each ablation) is the Hill-type muscle along the 20 tendons (Geyer & Herr's parameters).
MORPHOLOGY_OVERRIDES = {"muscle": "hill", **{name: "hill" for name in ABLATIONS}}


def _family(task, morphologies, description) -> TaskEntry:
    return TaskEntry(
        fb.full_body,
        task,
        morphologies,
        task.max_episode_steps,
        description,
        morphology_defaults=MORPHOLOGY_DEFAULTS,
        morphology_overrides=MORPHOLOGY_OVERRIDES,
    )


DOMAIN = Domain(
    "full_body",
    {
        "FullBodySquat": _family(
            FullBodySquat,
            (*MORPHOLOGIES, *ABLATIONS),
            "3D FullBody (20 Hill muscles or 8 motors, symmetric legs) squat from standing in 0.9 s (OC/MPC)",
        ),
        "FullBodyJump": _family(
            FullBodyJump,
            MORPHOLOGIES,
            "3D FullBody maximum-height jump from the squat, Pandy's objective at lift-off (OC/MPC)",
        ),
    },
)
