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
#: optimised squats and jumps, as the paper did (Suppl. B.1):
#: ``python -m myomorph.studies.full_body_tau_max --generations 30 --seeds 1 2 --workers 2``
#: (CMA-ES, population 36, 30 generations, c = 0.15 s; the medium budget's generations) printed
#:
#:     task           seed   cost    ankle_r    knee_r     hip_r   ankle_l    knee_l     hip_l    lumbar  cervical
#:     FullBodySquat     1  104.51      65.0      45.8      30.0      65.1      45.8      30.0      54.4      13.2
#:     FullBodySquat     2  103.32       9.8      38.1      31.5       9.8      38.1      31.6      51.9       8.4
#:     FullBodyJump      1   -1.03     107.0     103.7     113.7     107.0     103.7     113.7     156.4      29.1
#:     FullBodyJump      2   -1.03     106.8     104.8      93.2     106.8     104.8      93.2     153.4      29.8
#:
#: the peaks all in the jump; rounded up (the 8-generation study of issue 11 gave 95 / 122 / 45 /
#: 133 / 26). The paper optimised 100 generations: a longer study may use more (rerun and update).
TAU_MAX = (108.0, 105.0, 114.0, 108.0, 105.0, 114.0, 157.0, 30.0)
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
