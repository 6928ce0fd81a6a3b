<!-- Biped: a planar human model without arms for myomorph, written from the segment data of the
     OpenSim model gait10dof18musc (Ajay Seth; based on Delp et al. 1990, Anderson and Pandy 1999,
     2001, Yamaguchi and Zajac 1989; OpenSim models, https://github.com/opensim-org/opensim-models,
     Models/Gait10dof18musc). That model data is licensed Creative Commons CC BY 3.0
     (http://creativecommons.org/licenses/by/3.0/): masses, centres of mass, inertias, joint
     locations, joint ranges and the knee's coupled translation come from it. The geometry here
     (capsules) is our own; no meshes are used.

     Frames: OpenSim (x forward, y up, z right) maps to MuJoCo (x forward, z up, -y right), so the
     right leg is at negative y and every hinge turns about -y with OpenSim's sign (hip flexion,
     knee extension, ankle dorsiflexion, lumbar extension positive). Inertias (OpenSim Ixx Iyy Izz)
     become diaginertia (Ixx Izz Iyy).

     Root: pelvis slides pelvis_ty (up) and pelvis_tx (forward) and hinge pelvis_tilt; unlimited,
     no damping or armature. Controlled hinges (damping 1, armature 1, limited): lumbar, hip_r,
     knee_r, ankle_r, hip_l, knee_l, ankle_l. Ranges as the paper's released model (REFERENCE §7):
     hip -2.0944..1.5944, knee -2.0944..0.174533, lumbar -1.2708..1.7708; ankle: OpenSim's
     -1.5708..1.5708 with 0 = shank vertical and foot flat (the released 0.5708..1.5708 tilts the
     foot 32 deg toes-up when standing and excludes the reset draws).

     Knee: OpenSim moves the tibia origin with the knee angle q (parent frame translations t1, t2).
     Here two slides knee_tx_*, knee_ty_* before the hinge follow the 4th-order polynomial fit of
     REFERENCE §4 through joint equality constraints (MuJoCo: y - y0 = sum a_i (x - x0)^i), with
     the constant term in the tibia body position, so qpos0 satisfies the constraints exactly.

     qpos0 is standing: all joints 0, pelvis origin 0.946 m above the floor, soles on the floor
     (z = 0), COM 0.969 m, head top 1.68 m. Total mass 75.1646 kg.

     Contacts (REFERENCE §7): friction 0.9, condim 3, solref 0.02 1, solimp 0.8 0.8 0.01, margin
     0.001. Every segment collides with the floor; among themselves only the torso and the thighs
     collide (the legs move in parallel planes 0.167 m apart and cannot meet).
     Gravity 9.81 m/s^2 (the released code used 10). No actuators: a morphology adds them. -->
<mujoco model="biped">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.002" integrator="RK4" solver="Newton" iterations="50" tolerance="1e-10"
          gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45"
             width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="40 2" reflectance="0.1"/>
  </asset>
  <default>
    <geom friction="0.9" condim="3" solref="0.02 1" solimp="0.8 0.8 0.01" margin="0.001"
          contype="2" conaffinity="1" type="capsule" rgba="0.8 0.65 0.5 1"/>
    <default class="controlled">
      <joint type="hinge" axis="0 -1 0" damping="1" armature="1" stiffness="0" limited="true"/>
    </default>
    <default class="root">
      <joint damping="0" armature="0" stiffness="0" limited="false"/>
    </default>
    <default class="knee_slide">
      <joint type="slide" damping="0" armature="0" limited="false"/>
    </default>
    <default class="thigh">
      <geom contype="6" conaffinity="1"/>
    </default>
    <default class="trunk">
      <geom contype="2" conaffinity="5"/>
    </default>
    <site size="0.015" rgba="0.2 0.3 0.9 1" group="3"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 -2 4" dir="0 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="200 2 0.1" material="grid" contype="1" conaffinity="1"
          rgba="1 1 1 1"/>
    <body name="pelvis" pos="0 0 0.946">
      <joint name="pelvis_ty" class="root" type="slide" axis="0 0 1"/>
      <joint name="pelvis_tx" class="root" type="slide" axis="1 0 0"/>
      <joint name="pelvis_tilt" class="root" type="hinge" axis="0 -1 0"/>
      <inertial pos="-0.0707 0 0" mass="11.777" diaginertia="0.1028 0.0579 0.0871"/>
      <geom name="pelvis" fromto="-0.0707 -0.09 0 -0.0707 0.09 0" size="0.07"/>
      <site name="pelvis" pos="-0.0707 0 0"/>
      <camera name="track" mode="trackcom" pos="0 -3.2 0.15" xyaxes="1 0 0 0 0 1"/>

      <body name="femur_r" pos="-0.0707 -0.0835 -0.0661">
        <joint name="hip_r" class="controlled" range="-2.0944 1.5944"/>
        <inertial pos="0 0 -0.17" mass="9.3014" diaginertia="0.1339 0.1412 0.0351"/>
        <geom name="thigh_r" class="thigh" fromto="0 0 -0.02 -0.0036 0 -0.37" size="0.06"/>
        <body name="tibia_r" pos="-0.00363925 0 -0.395713">
          <joint name="knee_tx_r" class="knee_slide" axis="1 0 0"/>
          <joint name="knee_ty_r" class="knee_slide" axis="0 0 1"/>
          <joint name="knee_r" class="controlled" range="-2.0944 0.174533"/>
          <inertial pos="0 0 -0.1867" mass="3.7075" diaginertia="0.0504 0.0511 0.0051"/>
          <geom name="shank_r" fromto="0 0 -0.03 0 0 -0.40" size="0.045"/>
          <site name="tibia_r" pos="0 0 -0.1867"/>
          <body name="talus_r" pos="0 0 -0.43">
            <joint name="ankle_r" class="controlled" range="-1.5708 1.5708"/>
            <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
            <body name="calcn_r" pos="-0.04877 -0.00792 -0.04195">
              <inertial pos="0.1 0 0.03" mass="1.25" diaginertia="0.0014 0.0041 0.0039"/>
              <geom name="foot_r" fromto="0 0 0.012763 0.16 0 0.012763" size="0.025"/>
              <site name="heel_r" pos="0 0 -0.012237"/>
              <body name="toes_r" pos="0.1788 -0.00108 -0.002">
                <inertial pos="0.0346 0.0175 0.006" mass="0.2166" diaginertia="0.0001 0.0001 0.0002"/>
                <geom name="toes_r" fromto="0 0 0.009763 0.05 0 0.009763" size="0.02"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="femur_l" pos="-0.0707 0.0835 -0.0661">
        <joint name="hip_l" class="controlled" range="-2.0944 1.5944"/>
        <inertial pos="0 0 -0.17" mass="9.3014" diaginertia="0.1339 0.1412 0.0351"/>
        <geom name="thigh_l" class="thigh" fromto="0 0 -0.02 -0.0036 0 -0.37" size="0.06"/>
        <body name="tibia_l" pos="-0.00363925 0 -0.395713">
          <joint name="knee_tx_l" class="knee_slide" axis="1 0 0"/>
          <joint name="knee_ty_l" class="knee_slide" axis="0 0 1"/>
          <joint name="knee_l" class="controlled" range="-2.0944 0.174533"/>
          <inertial pos="0 0 -0.1867" mass="3.7075" diaginertia="0.0504 0.0511 0.0051"/>
          <geom name="shank_l" fromto="0 0 -0.03 0 0 -0.40" size="0.045"/>
          <site name="tibia_l" pos="0 0 -0.1867"/>
          <body name="talus_l" pos="0 0 -0.43">
            <joint name="ankle_l" class="controlled" range="-1.5708 1.5708"/>
            <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
            <body name="calcn_l" pos="-0.04877 0.00792 -0.04195">
              <inertial pos="0.1 0 0.03" mass="1.25" diaginertia="0.0014 0.0041 0.0039"/>
              <geom name="foot_l" fromto="0 0 0.012763 0.16 0 0.012763" size="0.025"/>
              <site name="heel_l" pos="0 0 -0.012237"/>
              <body name="toes_l" pos="0.1788 0.00108 -0.002">
                <inertial pos="0.0346 -0.0175 0.006" mass="0.2166" diaginertia="0.0001 0.0001 0.0002"/>
                <geom name="toes_l" fromto="0 0 0.009763 0.05 0 0.009763" size="0.02"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="torso" pos="-0.1007 0 0.0815">
        <joint name="lumbar" class="controlled" range="-1.2708 1.7708"/>
        <inertial pos="-0.03 0 0.32" mass="34.2366" diaginertia="1.4745 1.4314 0.7555"/>
        <geom name="trunk" class="trunk" fromto="-0.03 0 0.12 -0.03 0 0.40" size="0.12"/>
        <geom name="head" class="trunk" type="sphere" pos="0 0 0.5525" size="0.1"/>
        <site name="torso" pos="0 0 0"/>
        <site name="skull" pos="0 0 0.5525"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <!-- OpenSim knee translations (REFERENCE §4), constant terms in the tibia body position -->
    <joint name="knee_tx_r" joint1="knee_tx_r" joint2="knee_r"
           polycoef="0 -0.00626677 0.00280689 0.00134038 -0.000677624" solref="0.004 1"/>
    <joint name="knee_ty_r" joint1="knee_ty_r" joint2="knee_r"
           polycoef="0 0.00341345 -0.00558653 0.000669664 0.000567409" solref="0.004 1"/>
    <joint name="knee_tx_l" joint1="knee_tx_l" joint2="knee_l"
           polycoef="0 -0.00626677 0.00280689 0.00134038 -0.000677624" solref="0.004 1"/>
    <joint name="knee_ty_l" joint1="knee_ty_l" joint2="knee_l"
           polycoef="0 0.00341345 -0.00558653 0.000669664 0.000567409" solref="0.004 1"/>
  </equality>
</mujoco>
