"""Tendon length ranges taken over only the joints each tendon spans."""

import itertools

import mujoco
import numpy as np
import pytest

from myomorph.models import arm_hill
from myomorph.morphologies.hill import spanned_joints, tendon_length_ranges

LEG = """
<mujoco>
  <worldbody>
    <body name="pelvis" pos="0 0 1"><freejoint/>
      <geom type="sphere" size="0.1" mass="10"/><site name="p" pos="0.05 0 0"/>
      <body name="thigh"><joint name="hip" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.04" mass="3"/>
        <site name="t1" pos="0.05 0 -0.1"/><site name="t2" pos="0.05 0 -0.35"/>
        <body name="shank" pos="0 0 -0.4"><joint name="knee" axis="0 1 0" range="-2 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03" mass="2"/>
          <site name="s1" pos="0.04 0 -0.05"/>
          <body name="foot" pos="0 0 -0.4"><joint name="ankle" axis="0 1 0" range="-0.5 0.5"/>
            <geom type="box" size="0.1 0.04 0.02" mass="1"/><site name="f1" pos="-0.05 0 0"/>
          </body></body></body></body>
  </worldbody>
  <tendon>
    <spatial name="knee_ext"><site site="t2"/><site site="s1"/></spatial>
    <spatial name="hip_knee"><site site="p"/><site site="t1"/><site site="s1"/></spatial>
    <spatial name="knee_ankle"><site site="t2"/><site site="f1"/></spatial>
  </tendon>
</mujoco>
"""
JOINTS = ("hip", "knee", "ankle")


def test_spanned_joints_follow_the_tendon_path():
    model = mujoco.MjModel.from_xml_string(LEG)
    spans = [spanned_joints(model, t, JOINTS) for t in range(model.ntendon)]
    assert spans == [("knee",), ("hip", "knee"), ("knee", "ankle")]
    body = arm_hill()
    arm = body.spec().compile()
    assert [spanned_joints(arm, arm.tendon(t).id, body.joints) for t in body.tendons] == [
        ("shoulder",),
        ("shoulder",),
        ("elbow",),
        ("elbow",),
        ("shoulder", "elbow"),
        ("shoulder", "elbow"),
    ]


def test_ranges_equal_a_scan_of_every_joint_together():
    model = mujoco.MjModel.from_xml_string(LEG)
    lmin, lmax, rest = tendon_length_ranges(model, range(model.ntendon), JOINTS, grid=25)
    data = mujoco.MjData(model)
    adr = [model.joint(j).qposadr[0] for j in JOINTS]
    axes = [np.linspace(*model.jnt_range[model.joint(j).id], 25) for j in JOINTS]  # a finer product grid
    lengths = []
    for q in itertools.product(*axes):
        data.qpos[adr] = q
        mujoco.mj_fwdPosition(model, data)
        lengths.append(data.ten_length.copy())
    lengths = np.array(lengths)
    # each range is taken at grid points of the product grid, so it can only be as wide or narrower
    # by the grid's resolution; the monotonic tendons hit their extremes at the range ends exactly
    np.testing.assert_allclose(lmin, lengths.min(axis=0), atol=2e-4)
    np.testing.assert_allclose(lmax, lengths.max(axis=0), atol=2e-4)
    assert np.all(lmin <= rest) and np.all(rest <= lmax)


def test_a_spanned_joint_without_a_range_is_named():
    model = mujoco.MjModel.from_xml_string(
        LEG.replace('name="knee" axis="0 1 0" range="-2 0"', 'name="knee" axis="0 1 0"')
    )
    with pytest.raises(ValueError, match="knee"):
        tendon_length_ranges(model, range(model.ntendon), JOINTS)
