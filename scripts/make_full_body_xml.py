"""Write ``src/myomorph/models/assets/full_body.xml`` (the 3D FullBody) from the numbers below.

Run from the repository root: ``python scripts/make_full_body_xml.py``. The MJCF it writes is
the file the package loads; this script only keeps the derivation of its numbers (composite
masses, the trunk's centre of mass, the tendon via points) readable and repeatable. Every number
is explained in the XML's header comment, which this script writes too.
"""

from __future__ import annotations

import math
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "src" / "myomorph" / "models" / "assets" / "full_body.xml"

# --- OpenSim gait2392 / gait10dof18musc segments (REFERENCE.md section 4), OpenSim frame x fwd,
# y up, z right -> MuJoCo x fwd, y left, z up: (x, y, z)_os -> (x, -z, y); diag inertia
# (Ixx, Iyy, Izz)_os -> (Ixx, Izz, Iyy). The values below are already in MuJoCo axes (toe COM
# lateral offset dropped).
BODY_MASS_OS = 75.1646  # kg, the segments below summed
PELVIS = {"mass": 11.777, "com": (-0.0707, 0.0, 0.0), "inertia": (0.1028, 0.0579, 0.0871)}
FEMUR = {"mass": 9.3014, "com": (0.0, 0.0, -0.17), "inertia": (0.1339, 0.1412, 0.0351)}
TIBIA = {"mass": 3.7075, "com": (0.0, 0.0, -0.1867), "inertia": (0.0504, 0.0511, 0.0051)}
TALUS = {"mass": 0.1, "com": (0.0, 0.0, 0.0), "inertia": (0.001, 0.001, 0.001)}
CALCN = {"mass": 1.25, "com": (0.1, 0.0, 0.03), "inertia": (0.0014, 0.0041, 0.0039)}
TOES = {"mass": 0.2166, "com": (0.0346, 0.0, 0.006), "inertia": (0.0001, 0.0001, 0.0002)}
TORSO_OS = {"mass": 34.2366, "com": (-0.03, 0.0, 0.32), "inertia": (1.4745, 1.4314, 0.7555)}
HIP = (-0.0707, 0.0835, -0.0661)  # in the pelvis frame, y mirrored per side (right: -y)
KNEE = (-0.00363925, 0.0, -0.395713)  # OpenSim knee translation at q = 0, fixed here
ANKLE = (0.0, 0.0, -0.43)
CALCN_POS = (-0.04877, 0.00792, -0.04195)
TOES_POS = (0.1788, 0.00108, -0.002)
BACK = (-0.1007, 0.0, 0.0815)
SOLE_BELOW_CALCN = 0.0122  # the sole lies this far below the calcaneus origin (pelvis 0.946 m above it)
STAND_PENETRATION = 0.0014  # m, the feet's static penetration into the soft floor under the body weight

# --- head and arms split off the OpenSim torso (de Leva 1996, J Biomech 29:1223, male, fractions
# of body mass; segment lengths of his 1.741 m subject scaled to the model's 1.68 m stature)
STATURE_SCALE = 1.68 / 1.741
HEAD = {"frac": 0.0694, "length": 0.2429, "r_gyr": (0.362, 0.376, 0.312)}  # sag (x), trans (y), long (z)
UPPER_ARM = {"frac": 0.0271, "length": 0.2817, "com": 0.5772, "r_gyr": (0.285, 0.269, 0.158)}
FOREARM = {"frac": 0.0162, "length": 0.2689, "com": 0.4574, "r_gyr": (0.276, 0.265, 0.121)}
HAND = {"frac": 0.0061, "com_below_wrist": 0.06, "r_gyr_abs": (0.0521, 0.0426, 0.0333)}
CERVICAL = (0.0, 0.0, 0.42)  # C7/T1 in the torso frame (lumbar joint), our choice
HEAD_COM = (0.03, 0.0, 0.12)  # from the cervical joint
HEAD_RADIUS, HEAD_CENTRE = 0.10, 0.13  # sphere: top at 0.946 + 0.0815 + 0.42 + 0.23 = 1.68 m
SHOULDER = (-0.03, 0.18, 0.35)  # in the torso frame (y mirrored per side)

# --- tendon routing: (radius of the wrap cylinder, via-point distance from the joint centre)
# per joint crossing; side +1 = front (+x), -1 = back.
MUSCLES = {
    # name: crossings (joint, side, cylinder radius = moment arm at standing, wrap mode)
    "HFL": [("hip", +1, 0.08, "out")],
    "GLU": [("hip", -1, 0.08, "out")],
    "HAM": [("hip", -1, 0.08, "out"), ("knee", -1, 0.05, "in")],
    "RF": [("hip", +1, 0.08, "out"), ("knee", +1, 0.06, "out")],
    "VAS": [("knee", +1, 0.06, "out")],
    "GAS": [("knee", -1, 0.05, "in"), ("ankle", -1, 0.05, "out")],
    "SOL": [("ankle", -1, 0.05, "out")],
    "TA": [("ankle", +1, 0.04, "out")],
}
TRUNK_MUSCLES = {
    "LUM_F": [("lumbar", +1, 0.08, "out")],
    "LUM_E": [("lumbar", -1, 0.06, "out")],
    "CER_F": [("cervical", +1, 0.03, "out")],
    "CER_E": [("cervical", -1, 0.04, "out")],
}
#: via point distance from the joint centre along the segments, in cylinder radii, per wrap mode
#: and joint ("out": the tendon wraps the outside of the cylinder, "in": it is held against the
#: inside of it, MuJoCo's wrapping with a side site inside the cylinder)
VIA_RATIO = {"out": {"hip": 1.2, "knee": 2.0, "ankle": 1.0, "lumbar": 1.0, "cervical": 1.0}, "in": 2.5}
#: the outside side sites, tilted from the tendon's side towards the distal segment by this angle
SIDE_TILT = {"hip": 0.0, "knee": 0.8, "ankle": 0.0, "lumbar": 0.0, "cervical": 0.0}

# the segments either side of each joint, and their direction away from it (unit, body frame)
JOINT_SEGMENTS = {
    "hip": ("pelvis", (0, 0, 1), "femur", (0, 0, -1)),
    "knee": ("femur", (0, 0, 1), "tibia", (0, 0, -1)),
    "ankle": ("tibia", (0, 0, 1), "talus", (0, 0, -1)),
    "lumbar": ("pelvis", (0, 0, -1), "torso", (0, 0, 1)),
    "cervical": ("torso", (0, 0, -1), "head", (0, 0, 1)),
}
# origins and insertions (body, point in its frame). None: a short stub (STUB) beyond the first
# (last) via point along the segment, which keeps the muscle-tendon lengths near Geyer & Herr's
# l_opt + l_slack; soleus and tibialis anterior arise on the upper tibia, the triceps surae and
# tibialis anterior insert on the calcaneus.
STUB = 0.02
ENDS = {
    "HFL": (("pelvis", (0.0, 0.0, 0.16)), None),  # iliopsoas from the lumbar spine / iliac fossa
    "GLU": (("pelvis", (-0.17, 0.0, 0.13)), None),  # from the iliac crest and sacrum
    "HAM": (None, None),
    "RF": (None, None),
    "VAS": (None, None),
    "GAS": (None, ("calcn", (-0.005, 0.0, -0.01))),
    "SOL": (("tibia", (-0.02, 0.0, -0.15)), ("calcn", (-0.005, 0.0, -0.01))),
    "TA": (("tibia", (0.02, 0.0, -0.15)), ("calcn", (0.12, 0.0, 0.0))),
    "LUM_F": (("pelvis", (0.0, 0.0, -0.06)), ("torso", (0.08, 0.0, 0.25))),  # pubis to ribs
    "LUM_E": (("pelvis", (-0.16, 0.0, -0.03)), ("torso", (-0.06, 0.0, 0.20))),
    "CER_F": (("torso", (0.03, 0.0, 0.28)), None),  # from the sternum
    "CER_E": (("torso", (-0.04, 0.0, 0.25)), None),  # from the upper thoracic spine
}
JOINT_POS = {"hip": HIP, "knee": KNEE, "ankle": ANKLE, "lumbar": BACK, "cervical": CERVICAL}


def f(*xs: float) -> str:
    return " ".join(f"{x:.6g}" for x in xs)


def mirror(p, side: str):
    return (p[0], -p[1] if side == "r" else p[1], p[2])


def trunk_inertial():
    """Trunk = OpenSim torso minus head and arms; keeps the HAT centre of mass where OpenSim has it."""
    m_head = HEAD["frac"] * BODY_MASS_OS
    m_ua, m_fa, m_h = (x["frac"] * BODY_MASS_OS for x in (UPPER_ARM, FOREARM, HAND))
    l_ua, l_fa = UPPER_ARM["length"] * STATURE_SCALE, FOREARM["length"] * STATURE_SCALE
    head = [CERVICAL[i] + HEAD_COM[i] for i in range(3)]
    parts = [(m_head, head)]
    for s in (1, -1):
        sh = (SHOULDER[0], s * SHOULDER[1], SHOULDER[2])
        parts += [
            (m_ua, (sh[0], sh[1], sh[2] - UPPER_ARM["com"] * l_ua)),
            (m_fa, (sh[0], sh[1], sh[2] - l_ua - FOREARM["com"] * l_fa)),
            (m_h, (sh[0], sh[1], sh[2] - l_ua - l_fa - HAND["com_below_wrist"])),
        ]
    m_rest = sum(m for m, _ in parts)
    m_trunk = TORSO_OS["mass"] - m_rest
    com = [(TORSO_OS["mass"] * TORSO_OS["com"][i] - sum(m * p[i] for m, p in parts)) / m_trunk for i in range(3)]
    scale = m_trunk / TORSO_OS["mass"]
    return m_trunk, com, tuple(scale * x for x in TORSO_OS["inertia"]), m_head, (m_ua, m_fa, m_h), (l_ua, l_fa)


def gyr_inertia(m, length, r):
    return tuple(m * (k * length) ** 2 for k in r)


def inertial(d) -> str:
    return f'<inertial pos="{f(*d["com"])}" mass="{d["mass"]:.6g}" diaginertia="{f(*d["inertia"])}"/>'


def tendon_xml(name: str, side: str, crossings, ends) -> tuple[str, dict[str, list[str]], list[str]]:
    """The spatial tendon, plus the sites and wrap geoms it needs per body."""
    full = f"{name}_{side}" if side else name
    sites: dict[str, list[str]] = {}
    geoms: dict[str, list[str]] = {}
    path = []
    (ob, op), (ib, ip) = [(None, None) if e is None else e for e in ends]
    first = last = None
    for joint, s, r, mode in crossings:
        pb, pu, cb, cu = JOINT_SEGMENTS[joint]
        jp = mirror(JOINT_POS[joint], side or "l") if joint in ("hip",) else JOINT_POS[joint]
        d = (VIA_RATIO["in"] if mode == "in" else VIA_RATIO["out"][joint]) * r
        pv = tuple(jp[i] + d * pu[i] for i in range(3))
        pv = (pv[0] + s * r, pv[1], pv[2])
        cv = (s * r + d * cu[0], d * cu[1], d * cu[2])
        tag = f"{full}_{joint}"
        sites.setdefault(pb, []).append(f'<site name="{tag}_a" pos="{f(*pv)}"/>')
        if mode == "in":  # inside the cylinder, a fifth of the radius towards the tendon's side
            side_pos = (jp[0] + s * 0.2 * r, jp[1], jp[2])
        else:
            a, rs = SIDE_TILT[joint], r + 0.04
            side_pos = (jp[0] + s * rs * math.cos(a), jp[1], jp[2] + rs * math.sin(a) * cu[2])
        sites.setdefault(pb, []).append(f'<site name="{tag}_side" class="side" pos="{f(*side_pos)}"/>')
        sites.setdefault(cb, []).append(f'<site name="{tag}_b" pos="{f(*cv)}"/>')
        geoms.setdefault(cb, []).append(f'<geom name="{tag}_wrap" class="wrap" size="{r:.6g} 0.02" zaxis="0 1 0"/>')
        path += [
            f'<site site="{tag}_a"/>',
            f'<geom geom="{tag}_wrap" sidesite="{tag}_side"/>',
            f'<site site="{tag}_b"/>',
        ]
        if first is None:
            first = (pb, tuple(pv[i] + STUB * pu[i] for i in range(3)))
        last = (cb, tuple(cv[i] + STUB * cu[i] for i in range(3)))
    if ob is None:
        ob, op = first
    else:
        op = mirror(op, side or "l")
    if ib is None:
        ib, ip = last
    else:
        ip = mirror(ip, side or "l")
    sites.setdefault(ob, []).append(f'<site name="{full}_origin" pos="{f(*op)}"/>')
    sites.setdefault(ib, []).append(f'<site name="{full}_insertion" pos="{f(*ip)}"/>')
    path = [f'<site site="{full}_origin"/>'] + path + [f'<site site="{full}_insertion"/>']
    body = "\n      ".join(path)
    return f'    <spatial name="{full}">\n      {body}\n    </spatial>', sites, geoms


def main() -> None:
    m_trunk, trunk_com, trunk_I, m_head, (m_ua, m_fa, m_h), (l_ua, l_fa) = trunk_inertial()
    head_I = gyr_inertia(m_head, HEAD["length"] * STATURE_SCALE, HEAD["r_gyr"])
    ua_I = gyr_inertia(m_ua, l_ua, UPPER_ARM["r_gyr"])
    fa_I = gyr_inertia(m_fa, l_fa, FOREARM["r_gyr"])
    hand_I = tuple(m_h * k**2 for k in HAND["r_gyr_abs"])
    z0 = -(HIP[2] + KNEE[2] + ANKLE[2] + CALCN_POS[2]) + SOLE_BELOW_CALCN

    tendons, sites, geoms = [], {}, {}
    for side in ("r", "l"):
        for name, crossings in MUSCLES.items():
            t, s, g = tendon_xml(name, side, crossings, ENDS[name])
            tendons.append(t)
            for k, v in s.items():
                sites.setdefault(f"{k}_{side}" if k != "pelvis" else k, []).extend(v)
            for k, v in g.items():
                geoms.setdefault(f"{k}_{side}" if k != "pelvis" else k, []).extend(v)
    for name, crossings in TRUNK_MUSCLES.items():
        t, s, g = tendon_xml(name, "", crossings, ENDS[name])
        tendons.append(t)
        for k, v in s.items():
            sites.setdefault(k, []).extend(v)
        for k, v in g.items():
            geoms.setdefault(k, []).extend(v)

    def extra(body: str, indent: str) -> str:
        lines = geoms.get(body, []) + sites.get(body, [])
        return "".join(f"\n{indent}{x}" for x in lines)

    def leg(side: str) -> str:
        s = -1 if side == "r" else 1
        hip = mirror(HIP, side)
        calcn = mirror(CALCN_POS, side)
        toes = mirror(TOES_POS, side)
        i = "          "
        return f"""
      <body name="femur_{side}" pos="{f(*hip)}">
        <joint name="hip_{side}" class="hip"/>
        {inertial(FEMUR)}
        <geom name="thigh_{side}" type="capsule" fromto="0 0 -0.03 {f(*KNEE[:2], KNEE[2] + 0.03)}" size="0.055"/>{extra(f"femur_{side}", "        ")}
        <body name="tibia_{side}" pos="{f(*KNEE)}">
          <joint name="knee_{side}" class="knee"/>
          {inertial(TIBIA)}
          <geom name="shank_{side}" type="capsule" fromto="0 0 -0.03 0 0 -0.40" size="0.045"/>{extra(f"tibia_{side}", i)}
          <body name="talus_{side}" pos="{f(*ANKLE)}">
            <joint name="ankle_{side}" class="ankle"/>
            {inertial(TALUS)}{extra(f"talus_{side}", i + "  ")}
            <body name="calcn_{side}" pos="{f(*calcn)}">
              {inertial(CALCN)}
              <geom name="foot_{side}" type="box" pos="0.09 0 0.025" size="0.1 0.04 0.02" contype="0"/>
              <geom name="heel_{side}_in" class="contact" pos="-0.01 {0.02 * -s:.6g} {0.02 - SOLE_BELOW_CALCN:.6g}"/>
              <geom name="heel_{side}_out" class="contact" pos="-0.01 {0.02 * s:.6g} {0.02 - SOLE_BELOW_CALCN:.6g}"/>
              <geom name="ball_{side}_in" class="contact" pos="0.17 {0.035 * -s:.6g} {0.02 - SOLE_BELOW_CALCN:.6g}"/>
              <geom name="ball_{side}_out" class="contact" pos="0.17 {0.035 * s:.6g} {0.02 - SOLE_BELOW_CALCN:.6g}"/>{extra(f"calcn_{side}", i + "    ")}
              <body name="toes_{side}" pos="{f(*toes)}">
                {inertial(TOES)}
                <geom name="toe_{side}" class="contact" pos="0.04 0 {0.02 - SOLE_BELOW_CALCN - TOES_POS[2]:.6g}"/>
              </body>
            </body>
          </body>
        </body>
      </body>"""

    def arm(side: str) -> str:
        sh = mirror(SHOULDER, side)
        abd_axis = "-1 0 0" if side == "r" else "1 0 0"
        return f"""
        <body name="upper_arm_{side}" pos="{f(*sh)}">
          <joint name="shoulder_flex_{side}" class="shoulder" axis="0 -1 0" range="-1.0 3.0"/>
          <joint name="shoulder_abd_{side}" class="shoulder" axis="{abd_axis}" range="-0.2 2.5"/>
          <inertial pos="0 0 {-UPPER_ARM["com"] * l_ua:.6g}" mass="{m_ua:.6g}" diaginertia="{f(*ua_I)}"/>
          <geom name="upper_arm_{side}" type="capsule" fromto="0 0 -0.02 0 0 {-l_ua + 0.02:.6g}" size="0.04"/>
          <body name="forearm_{side}" pos="0 0 {-l_ua:.6g}">
            <joint name="elbow_{side}" class="elbow" axis="0 -1 0" range="0 2.5"/>
            <inertial pos="0 0 {-FOREARM["com"] * l_fa:.6g}" mass="{m_fa:.6g}" diaginertia="{f(*fa_I)}"/>
            <geom name="forearm_{side}" type="capsule" fromto="0 0 -0.02 0 0 {-l_fa + 0.02:.6g}" size="0.032"/>
            <body name="hand_{side}" pos="0 0 {-l_fa:.6g}">
              <inertial pos="0 0 {-HAND["com_below_wrist"]:.6g}" mass="{m_h:.6g}" diaginertia="{f(*hand_I)}"/>
              <geom name="hand_{side}" type="sphere" pos="0 0 -0.06" size="0.045"/>
            </body>
          </body>
        </body>"""

    header = HEADER.format(
        m_head=m_head,
        m_trunk=m_trunk,
        m_ua=m_ua,
        m_fa=m_fa,
        m_h=m_h,
        l_ua=l_ua,
        l_fa=l_fa,
        trunk_com=f(*[round(c, 6) + 0.0 for c in trunk_com]),
        trunk_I=f(*trunk_I),
        z0=z0,
    )
    xml = f"""{header}
<mujoco model="full_body">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4"/>
  <size memory="4M"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <default>
    <joint type="hinge" axis="0 -1 0" limited="true" solreflimit="0.02 1" damping="0"/>
    <geom contype="1" conaffinity="0" condim="3" friction="1 0.005 0.0001" solimp="0.01 0.95 0.002" density="0" rgba="0.8 0.6 0.4 1"/>
    <site size="0.006" rgba="0.7 0.2 0.2 1" group="4"/>
    <tendon width="0.005" rgba="0.7 0.2 0.2 1"/>
    <default class="hip"><joint range="-0.35 1.57"/></default>
    <default class="knee"><joint range="-2.11 0"/></default>
    <default class="ankle"><joint range="-0.52 0.52"/></default>
    <default class="lumbar"><joint range="-0.26 0.26"/></default>
    <default class="cervical"><joint range="-0.52 0.52"/></default>
    <default class="shoulder"><joint damping="2"/></default>
    <default class="elbow"><joint damping="1"/></default>
    <default class="contact">
      <geom type="sphere" size="0.02" rgba="0.3 0.3 0.3 1"/>
    </default>
    <default class="wrap">
      <geom type="cylinder" contype="0" rgba="0.5 0.1 0.8 0.25" group="3"/>
    </default>
    <default class="side">
      <site size="0.004" rgba="0 0.7 0 1" group="3"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="1" rgba="0.85 0.85 0.85 1"/>
    <body name="pelvis" pos="0 0 {z0:.6g}">
      <freejoint name="root"/>
      <camera name="track" mode="trackcom" pos="0 -3 0.1" xyaxes="1 0 0 0 0 1"/>
      {inertial(PELVIS)}
      <geom name="pelvis" type="ellipsoid" pos="-0.07 0 0" size="0.1 0.14 0.07"/>
      <site name="pelvis" pos="0 0 0" group="2"/>{extra("pelvis", "      ")}{leg("r")}{leg("l")}
      <body name="torso" pos="{f(*BACK)}">
        <joint name="lumbar" class="lumbar"/>
        <inertial pos="{f(*trunk_com)}" mass="{m_trunk:.6g}" diaginertia="{f(*trunk_I)}"/>
        <geom name="torso" type="capsule" fromto="-0.03 0 0.08 -0.03 0 0.33" size="0.13"/>{extra("torso", "        ")}
        <body name="head" pos="{f(*CERVICAL)}">
          <joint name="cervical" class="cervical"/>
          <inertial pos="{f(*HEAD_COM)}" mass="{m_head:.6g}" diaginertia="{f(*head_I)}"/>
          <geom name="head" type="sphere" pos="0.02 0 {HEAD_CENTRE}" size="{HEAD_RADIUS}"/>
          <site name="head" pos="0.02 0 {HEAD_CENTRE + HEAD_RADIUS:.6g}" group="2"/>{extra("head", "          ")}
        </body>{arm("r")}{arm("l")}
      </body>
    </body>
  </worldbody>
  <tendon>
{chr(10).join(tendons)}
  </tendon>
  <keyframe>
    <key name="stand" qpos="{f(0, 0, z0 - STAND_PENETRATION, 1, 0, 0, 0)} {" ".join(["0"] * 14)}"/>
  </keyframe>
</mujoco>
"""
    OUT.write_text(xml)
    print(f"wrote {OUT} (trunk {m_trunk:.4f} kg at {f(*trunk_com)}, head {m_head:.4f} kg)")


HEADER = """<!-- FullBody: a 3D human for squatting and jumping (the paper's FullBody / demoa allmin,
     Walter et al. 2021, which is not public), written for myomorph from the OpenSim
     gait2392 / gait10dof18musc segment data (Delp et al. 1990, Anderson & Pandy; OpenSim
     models, CC BY 3.0, https://simtk.org/projects/opensim; credit: the OpenSim project).
     Generated by scripts/make_full_body_xml.py (the derivations); no actuators: a morphology
     adds them (joint motors, or Hill-type muscles along the 20 spatial tendons).

     Frame: z up, x forward, y left (OpenSim (x, y, z) -> MuJoCo (x, -z, y)). Gravity -9.81.
     Physics: 1 ms step, RK4 (what the Hill muscle coupling needs, as ArmHill), control every
     10 ms (frame skip 10, models/full_body.py).

     Segments (OpenSim, REFERENCE.md section 4): pelvis 11.777 kg, femur 9.3014, tibia 3.7075,
     talus 0.1, calcaneus 1.25, toes 0.2166 kg per leg, with OpenSim's centre-of-mass offsets and
     inertias (talus, calcaneus and toe inertias: gait2392's small values, rounded); the
     OpenSim torso (34.2366 kg, the head, arms and trunk lumped) is split into
       * head {m_head:.4f} kg = 6.94 % of the 75.16 kg body (de Leva 1996, J Biomech 29:1223,
         male head + neck), radii of gyration from de Leva (length 0.2429 m x 1.68 / 1.741);
         the cervical joint (C7/T1) 0.42 m above the lumbar joint, head centre of mass 0.12 m
         above it and 0.03 m forward (our choice; head top at 1.68 m as the Biped's);
       * two arms (de Leva: upper arm 2.71 %, forearm 1.62 %, hand 0.61 % of body mass:
         {m_ua:.4f}, {m_fa:.4f}, {m_h:.4f} kg; upper arm {l_ua:.4f} m, forearm {l_fa:.4f} m),
         shoulders 0.35 m above the lumbar joint, 0.18 m lateral, 0.03 m behind it (ours);
       * the trunk, {m_trunk:.4f} kg, the rest, placed at {trunk_com} (torso frame) so that the
         head-arms-trunk centre of mass stays at OpenSim's (-0.03, 0, 0.32) with the arms
         hanging; its inertia is OpenSim's torso inertia scaled by the mass ratio: {trunk_I}.
     Total mass 75.1646 kg (measured by tests/test_full_body_model.py).

     Joints: a free root at the pelvis (origin {z0:.4f} m above the floor when standing);
     eight controlled hinges about the lateral axis (0 -1 0), in qpos order hip_r, knee_r,
     ankle_r, hip_l, knee_l, ankle_l, lumbar, cervical (action order, models/full_body.py:
     ankle_r, knee_r, hip_r, ankle_l, knee_l, hip_l, lumbar, cervical). Signs as OpenSim's: hip + = flexion, knee - = flexion,
     ankle + = dorsiflexion, lumbar and cervical + = extension (backwards). The knee is a plain
     hinge at OpenSim's q = 0 knee position (-0.0036, 0, -0.3957) below the hip: the coupled
     knee translation of OpenSim (a few mm over the range) is left out. The feet (talus,
     calcaneus, toes) are rigid: no subtalar or toe joint.
     Ranges (rad): hip -0.35..1.57, knee -2.11..0, ankle -0.52..0.52, lumbar -0.26..0.26,
     cervical -0.52..0.52: widths equal to the paper's S_theta (Table 5, "human joint angle
     limits"), placed by us around standing (knee locked straight at its limit).
     Joint limits: MuJoCo's soft limit constraints (solreflimit 0.02 1: inside the range there is
     no force at all, beyond it a one-sided spring-damper with a 20 ms time constant, critically
     damped, relative to the joint's effective inertia; demoa's limits are linear one-sided
     spring-dampers with fixed k, d, which MuJoCo has no passive element for: a fixed tendon's
     dead-band spring gives the spring but not a one-sided damper). No springs and no damping on
     the controlled joints.
     Arms (passive, uncontrolled): shoulder flexion (-1..3 rad) and abduction (-0.2..2.5 rad)
     hinges with damping 2 N m s/rad, elbow (0..2.5 rad) with 1 N m s/rad, no springs.
     DoF: 6 (root) + 8 (controlled) + 6 (arms) = 20, as demoa's allmin.

     Contact: only the body against the floor (body geoms contype 1 conaffinity 0, floor 1 1;
     no self-collision). Each foot has five contact spheres (r 0.02 m): two at the heel, two at
     the metatarsal heads, one under the toes (heel spheres 1 cm behind the calcaneus origin,
     our choice); the sole lies 0.0122 m below the calcaneus origin.
     Friction 1 (sliding), condim 3, solref 0.02 1 (MuJoCo's default), solimp 0.01 0.95 0.002:
     the contact impedance rises from ~0 at first touch to 0.95 at 2 mm penetration, so contact
     forces start continuously; with MuJoCo's default (0.9 at first touch) halving the 1 ms
     step moved a 0.9 s stimulated Hill-muscle movement by 2.4e-3 rad, with this by 1e-4 rad
     (without contacts 1.3e-4). Standing, the feet sink 1.4 mm into the floor: the keyframe
     starts there.

     Tendons (20 spatial tendons for Hill-type MTUs; models/full_body.py has their parameters):
     per leg (suffix _r, _l) HFL (iliopsoas), GLU (glutei), HAM (hamstrings, hip + knee), RF
     (rectus femoris, hip + knee), VAS (vasti), GAS (gastrocnemius, knee + ankle), SOL (soleus),
     TA (tibialis anterior); LUM_F, LUM_E (lumbar flexor and extensor), CER_F, CER_E (cervical).
     At every joint a tendon crosses it runs from a via point on the proximal segment, over a
     wrapping cylinder centred on the joint axis, to a via point on the distal segment; the via
     points lie on the line tangent to the cylinder at standing, so every moment arm at the
     standing posture equals its cylinder's radius, the published constant moment arm (Song &
     Geyer 2015 / Geyer & Herr 2010; trunk ours): hip 0.08 (HFL, GLU, HAM, RF), knee 0.06
     (VAS, RF), 0.05 (HAM, GAS), ankle 0.05 (SOL, GAS), 0.04 (TA), lumbar 0.08 (LUM_F), 0.06
     (LUM_E), cervical 0.03 (CER_F), 0.04 (CER_E) m. Wrapping modes:
       * outside (side site outside the cylinder; every crossing but the knee flexors'): while
         the joint bends away from the tendon it lies on the cylinder (moment arm = radius);
         bending towards it, the tendon leaves the cylinder and the moment arm grows (via
         points 1.2 radii from the joint centre at the hip, 2 at the knee, 1 at ankle, lumbar,
         cervical: up to 1.56x at 90 deg hip flexion, 1.2x at the other range ends);
       * inside (side site inside the cylinder; HAM and GAS at the knee, via points 2.5 radii
         away): the tendon is held against the inside of the cylinder, its moment arm falls
         with knee flexion (0.05 m straight, 0.04 at 60 deg, 0.01 at 121 deg), the shape of
         Geyer & Herr's knee flexor lever arms.
     Over every joint range each tendon keeps its sign. Origins and insertions: short stubs
     (0.02 m) beyond the outermost via points, except HFL (from the lumbar spine), GLU (iliac
     crest), SOL and TA (upper tibia), the triceps surae (calcaneus), TA (medial foot) and the
     trunk and neck muscles (pubis to ribs, pelvis to thoracic spine, sternum and upper
     thoracic spine to the head); their lengths at Geyer & Herr's reference postures are in
     models/full_body.py. Knee side sites are tilted 0.8 rad towards the shank (the deep-flexion
     wrap keeps its side).
     Wrapping geoms and tendon sites collide with nothing.

     Sites "pelvis" (the pelvis origin, mid-ASIS) and "head" (the top of the head).
     Camera "track" follows the body's centre of mass from the side. Keyframe "stand": upright,
     all hinges at 0, feet flat on the floor (1.4 mm deep, the static penetration). -->"""


if __name__ == "__main__":
    main()
