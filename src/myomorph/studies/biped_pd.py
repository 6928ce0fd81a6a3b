"""The Biped's PD gains, checked by a step response with the pelvis held in the air.

``step_response(joint, step)`` builds the Biped with the ``pd`` morphology of
:mod:`myomorph.envs.domains.biped` (its gains unless given), fixes the pelvis 0.6 m higher than
standing (the root joints removed, so the feet swing free under gravity), holds every PD target at
the joint's rest angle and moves one joint's target by ``step`` at t = 0. ``python -m
myomorph.studies.biped_pd`` prints the table the domain's ``PD_GAINS`` comment quotes.
"""

from __future__ import annotations

import mujoco
import numpy as np

from myomorph.envs.domains import biped as biped_domain
from myomorph.models.biped import ROOT_JOINTS, biped
from myomorph.morphologies import make_morphology


def _held_model(kp, kd, tau_max: float) -> tuple[mujoco.MjModel, list[str]]:
    body = biped()
    spec = body.spec()
    morph = make_morphology("pd", kp=kp, kd=kd, tau_max=tau_max)
    morph.build(spec, body)
    for name in ROOT_JOINTS:
        spec.delete(spec.joint(name))
    pelvis = spec.body("pelvis")
    pelvis.pos = [pelvis.pos[0], pelvis.pos[1], pelvis.pos[2] + 0.6]
    return spec.compile(), list(body.joints)


def step_response(
    joint: str, step: float = 0.3, duration: float = 0.6, kp=None, kd=None, tau_max: float = biped_domain.TAU_MAX
) -> dict[str, float]:
    """One joint's response to a target step of ``step`` rad (the others hold their rest angle).

    Returns:
        ``rise_90_s`` (time to 90 % of the step; nan if never), ``overshoot`` (fraction of the
        step beyond it), ``final_error_rad`` (target minus angle at the end, e.g. a gravity sag),
        ``peak_torque`` (N m) of that joint.
    """
    gains = biped_domain.PD_GAINS
    model, joints = _held_model(gains["kp"] if kp is None else kp, gains["kd"] if kd is None else kd, tau_max)
    if joint not in joints:
        raise ValueError(f"biped_pd: unknown joint {joint!r}; controlled: {joints}")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    i = joints.index(joint)
    j = model.joint(joint)
    lo, hi = j.range
    target = np.zeros(len(joints))
    target[i] = step
    data.ctrl[:] = [
        (t - 0.5 * (model.joint(n).range[0] + model.joint(n).range[1]))
        / (0.5 * (model.joint(n).range[1] - model.joint(n).range[0]))
        for n, t in zip(joints, target)
    ]
    if not lo < step < hi:
        raise ValueError(f"biped_pd: step {step} is outside {joint}'s range ({lo}, {hi})")
    n = int(round(duration / model.opt.timestep))
    q, tau = np.zeros(n), np.zeros(n)
    for k in range(n):
        mujoco.mj_step(model, data)
        q[k] = data.qpos[j.qposadr[0]]
        tau[k] = data.qfrc_actuator[j.dofadr[0]]
    reached = np.nonzero(q / step >= 0.9)[0]
    return {
        "rise_90_s": float((reached[0] + 1) * model.opt.timestep) if reached.size else float("nan"),
        "overshoot": float(max(0.0, q.max() / step - 1.0) if step > 0 else max(0.0, q.min() / step - 1.0)),
        "final_error_rad": float(step - q[-1]),
        "peak_torque": float(np.abs(tau).max()),
    }


def main() -> None:
    print("joint      step [rad]  rise 90% [s]  overshoot  final error [rad]  peak torque [N m]")
    for joint in ("lumbar", "hip_r", "knee_r", "ankle_r"):
        step = -0.3 if joint == "knee_r" else 0.3  # the knee bends to negative angles
        r = step_response(joint, step)
        print(
            f"{joint:10s} {step:10.2f} {r['rise_90_s']:13.3f} {r['overshoot']:10.3f} "
            f"{r['final_error_rad']:18.4f} {r['peak_torque']:18.1f}"
        )


if __name__ == "__main__":
    main()
