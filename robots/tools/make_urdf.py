#!/usr/bin/env python3
"""Writes robots/{morf,laikago,alpha}/*.urdf from the numbers below (stdlib only).

The URDFs are checked in; run this only after changing a number here:

    python3 robots/tools/make_urdf.py

Every inertia is computed from the link's geometry and mass (solid box, solid cylinder for a
capsule segment, solid sphere), so it is positive definite and satisfies the triangle
inequality by construction (robot_model's tests check every URDF shipped). Numbers that are
published (the paper, the authors' code, Unitree's Laikago description) are marked "published"; the others
are our choice and marked "chosen". Every link's frame, joint axis and sign convention is
described in the XML comment at the top of each file.

It also prints, per leg, the foot position in the initial static pose, to check that the
robot.yaml poses put all feet on one plane.
"""

import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
ROBOTS = os.path.dirname(HERE)


def f(x):
    s = f"{x:.9g}"
    return "0" if s == "-0" else s


def v3(a):
    return " ".join(f(x) for x in a)


def box_inertia(m, sx, sy, sz):
    return (m * (sy * sy + sz * sz) / 12, m * (sx * sx + sz * sz) / 12, m * (sx * sx + sy * sy) / 12)


def rod_inertia(m, r, length, axis):
    """Solid cylinder of radius r, length `length` along `axis` ('x', 'y' or 'z')."""
    a = m * r * r / 2
    t = m * (3 * r * r + length * length) / 12
    return {"x": (a, t, t), "y": (t, a, t), "z": (t, t, a)}[axis]


def sphere_inertia(m, r):
    i = 2 * m * r * r / 5
    return (i, i, i)


class Urdf:
    def __init__(self, name, header):
        self.name = name
        self.parts = [f'<?xml version="1.0"?>\n<!--\n{header.strip()}\n-->\n<robot name="{name}">\n']

    def link(self, name, mass, com, inertia, collisions, comment=None):
        out = []
        if comment:
            out.append(f"  <!-- {comment} -->\n")
        out.append(f'  <link name="{name}">\n')
        out.append("    <inertial>\n")
        out.append(f'      <origin xyz="{v3(com)}" rpy="0 0 0"/>\n')
        out.append(f'      <mass value="{f(mass)}"/>\n')
        ixx, iyy, izz = inertia
        out.append(
            f'      <inertia ixx="{f(ixx)}" ixy="0" ixz="0" iyy="{f(iyy)}" iyz="0" izz="{f(izz)}"/>\n'
        )
        out.append("    </inertial>\n")
        for xyz, rpy, geom in collisions:
            out.append("    <collision>\n")
            out.append(f'      <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>\n')
            out.append(f"      <geometry>{geom}</geometry>\n")
            out.append("    </collision>\n")
        out.append("  </link>\n")
        self.parts.append("".join(out))

    def joint(self, name, kind, parent, child, xyz, rpy, axis=None, limit=None, comment=None):
        out = []
        if comment:
            out.append(f"  <!-- {comment} -->\n")
        out.append(f'  <joint name="{name}" type="{kind}">\n')
        out.append(f'    <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>\n')
        out.append(f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n')
        if axis is not None:
            out.append(f'    <axis xyz="{v3(axis)}"/>\n')
        if limit is not None:
            lo, hi, effort, vel = limit
            out.append(
                f'    <limit lower="{f(lo)}" upper="{f(hi)}" effort="{f(effort)}" velocity="{f(vel)}"/>\n'
            )
        out.append("  </joint>\n")
        self.parts.append("".join(out))

    def write(self, path):
        self.parts.append("</robot>\n")
        with open(path, "w") as fh:
            fh.write("".join(self.parts))
        print(f"wrote {os.path.relpath(path, ROBOTS)}")


def capsule(r, length):
    return f'<capsule radius="{f(r)}" length="{f(length)}"/>'


def sphere(r):
    return f'<sphere radius="{f(r)}"/>'


def boxg(sx, sy, sz):
    return f'<box size="{f(sx)} {f(sy)} {f(sz)}"/>'


D = math.radians
ALONG_X = (0, math.pi / 2, 0)  # rpy turning a URDF capsule (axis z) onto the link's x axis


def insect_leg(u, leg, side, mount_xyz, seg, lim, effort, vel):
    """A TC-CF-FT leg whose segments lie along each link's x axis (pointing away from the body).

    seg: dict coxa/femur/tibia -> (length m, radius m, mass kg), foot -> (radius, mass).
    lim: dict tc/cf/ft -> (lower, upper) rad, tc given as (backward, forward) for the leg.
    """
    p = leg.lower()
    yaw = math.pi / 2 if side == "left" else -math.pi / 2
    # TC about +z: positive moves a left leg backward and a right leg forward.
    tc_back, tc_fwd = lim["tc"]
    tc = (-tc_fwd, tc_back) if side == "left" else (-tc_back, tc_fwd)
    parts = [("coxa", "tc", (0, 0, 1), tc), ("femur", "cf", (0, -1, 0), lim["cf"]), ("tibia", "ft", (0, -1, 0), lim["ft"])]
    parent, origin, rpy = "base_link", mount_xyz, (0, 0, yaw)
    for name, role, axis, (lo, hi) in parts:
        length, r, m = seg[name]
        child = f"{p}_{name}"
        u.joint(f"{p}_{role}", "revolute", parent, child, origin, rpy, axis, (lo, hi, effort, vel))
        u.link(
            child,
            m,
            (length / 2, 0, 0),
            rod_inertia(m, r, length, "x"),
            [((length / 2, 0, 0), ALONG_X, capsule(r, length))],
        )
        parent, origin, rpy = child, (length, 0, 0), (0, 0, 0)
    fr, fm = seg["foot"]
    u.joint(f"{p}_foot_fixed", "fixed", parent, f"{p}_foot", origin, (0, 0, 0))
    u.link(f"{p}_foot", fm, (0, 0, 0), sphere_inertia(fm, fr), [((0, 0, 0), (0, 0, 0), sphere(fr))])


def insect_foot(seg, mount, pose, side):
    """Foot centre in the body frame for pose (tc_forward, cf, ft), rad, side-independent x."""
    tc, cf, ft = pose
    lc, lf, lt = seg["coxa"][0], seg["femur"][0], seg["tibia"][0]
    reach = lc + lf * math.cos(cf) + lt * math.cos(cf + ft)
    z = lf * math.sin(cf) + lt * math.sin(cf + ft)
    x = mount[0] + reach * math.sin(tc)
    y = abs(mount[1]) + reach * math.cos(tc)
    return x, y, mount[2] + z


# ---------------------------------------------------------------------------------------------
# MORF
MORF_HEADER = """
MORF (Modular Robot Framework, SDU), compact hexapod configuration, written for this project.
Z up, x forward, y left (REP-103). Legs L1 L2 L3 (left front, middle, hind), R1 R2 R3.

Published (a public inverse-kinematics project for MORF, and the authors' controller code):
  body-to-coxa offset 0.0170 m, coxa 0.0398 m, femur 0.0701 m, tibia 0.1154 m.
  Joint ranges: the REAL robot's joint limiter, which this URDF's <limit>s are (simulation,
  controller clamp and both bridges read them from here): TC front -110..22 deg (22 deg
  backward, 110 forward; mirrored left/right), middle -22..22 deg, hind the fore-aft mirror of
  the front (its range is not published); CF -5..130 deg; FT -80..0 deg in the authors'
  convention. (Their simulation allowed CF -60..130 and FT -175..0, more than the robot can.)
  FT zero convention: the authors' FT 0 is the tibia perpendicular to the femur (the servo's
  centre position on MORF's right-angle tibia bracket), negative folding it towards the
  femur. In this URDF FT 0 is a straight leg, so the authors' -80..0 deg is -170..-90 deg
  here. Why: the published -80..0 deg cannot hold a standing hexapod in a straight-leg
  convention (it would stand on tibiae pointing outward or up), while in the perpendicular
  convention the standing pose (tibia 100 deg below the femur, FT -100 deg here) is 10 deg
  inside. Confirm on the robot with the calibration (hardware.yaml) before the first run.
  The standing pose (robots/morf/robot.yaml) is FT -120 deg here, 30 deg inside.
  Servos: Dynamixel XM430-class, 4.1 N m stall torque, 4.8 rad/s no-load speed (effort, velocity).
Chosen (not published):
  body box 0.26 x 0.12 x 0.05 m, 1.9 kg (frame, battery, computer, IMU, the six TC servos);
  legs mounted at x = +0.11 / 0 / -0.11 m, y = +-(0.06 + 0.017) m, z = 0 (body centre);
  coxa 0.12 kg (CF servo ~82 g + bracket), femur 0.11 kg (FT servo + bracket),
  tibia 0.04 kg (carbon tube), foot 0.01 kg rubber sphere r = 0.012 m;
  segment collision capsules r = 0.015 / 0.014 / 0.008 m. Total mass 3.58 kg.
  Inertias: solid box / cylinder / sphere of the stated size and mass.
Conventions: each leg frame has x pointing away from the body. TC about +z (positive =
  left leg backward, right leg forward: left_mirror_signs -1 for TC), CF and FT about -y of the
  leg frame (positive lifts the femur / tibia; FT = 0 is a straight leg, negative folds down).
"""


def morf():
    seg = {
        "coxa": (0.0398, 0.015, 0.12),
        "femur": (0.0701, 0.014, 0.11),
        "tibia": (0.1154, 0.008, 0.04),
        "foot": (0.012, 0.01),
    }
    u = Urdf("morf", MORF_HEADER)
    body = (0.26, 0.12, 0.05)
    u.link("base_link", 1.9, (0, 0, 0), box_inertia(1.9, *body), [((0, 0, 0), (0, 0, 0), boxg(*body))])
    # The real limiter (see MORF_HEADER): CF -5..130 deg, FT -80..0 deg in the authors'
    # perpendicular-tibia convention = -170..-90 deg in this URDF's straight-leg convention.
    cf = (D(-5), D(130))
    ft = (D(-170), D(-90))
    tc = {"1": (D(22), D(110)), "2": (D(22), D(22)), "3": (D(110), D(22))}  # (backward, forward)
    xs = {"1": 0.11, "2": 0.0, "3": -0.11}
    for side, s, sy in (("left", "L", 1), ("right", "R", -1)):
        for k in "123":
            insect_leg(u, f"{s}{k}", side, (xs[k], sy * 0.077, 0), seg, {"tc": tc[k], "cf": cf, "ft": ft}, 4.1, 4.8)
    u.write(os.path.join(ROBOTS, "morf", "morf.urdf"))
    for k, tcf in (("1", D(20)), ("2", 0.0), ("3", D(-20))):
        x, y, z = insect_foot(seg, (xs[k], 0.077, 0), (tcf, D(30), D(-120)), "left")
        print(f"  morf leg {k}: foot at x {x:.4f} y {y:.4f} z {z:.4f} (sole {z - seg['foot'][0]:.4f})")


# ---------------------------------------------------------------------------------------------
# Alpha
ALPHA_HEADER = """
Alpha (SDU dung-beetle hexapod), written for this project. Z up, x forward, y left.
Published: modelled after a dung beetle at 1:22 scale; front, middle and hind legs differ in
  length and range; three joints per leg (TC, CF, FT); an extra body joint at the back that the
  paper keeps fixed (here: abdomen_fixed, a fixed joint).
Chosen (no dimensions are published; a ~2 cm Scarabaeus-like beetle scaled 22x):
  thorax (base_link) box 0.20 x 0.16 x 0.07 m, 1.5 kg; abdomen box 0.18 x 0.19 x 0.06 m,
  0.6 kg, its centre 0.18 m behind the thorax centre and 1 cm higher (fixed joint).
  Mounts (x, +-y) m: front (+0.08, 0.085), middle (-0.01, 0.09), hind (-0.075, 0.105): the
    coxae hinge just outside the thorax, the hind legs in front of the abdomen.
  Segments (length m, radius m, mass kg), servos MX-64-class (6.0 N m stall, 6.6 rad/s):
    front  coxa 0.030/0.018/0.15, femur 0.100/0.016/0.16, tibia 0.125/0.010/0.06 (short digging legs)
    middle coxa 0.030/0.018/0.15, femur 0.125/0.016/0.17, tibia 0.150/0.010/0.07
    hind   coxa 0.030/0.018/0.15, femur 0.150/0.016/0.18, tibia 0.185/0.010/0.08 (long pushing legs)
    feet: spheres r = 0.014 m, 0.01 kg.
  Ranges (deg; TC from the lateral direction, + forward): front TC 15..60, CF -40..80,
    FT -130..0; middle TC -20..20, CF -50..80, FT -140..0; hind TC -60..-15, CF -50..80,
    FT -140..0. Chosen so that no command inside them puts a leg into the body or into
    another leg (paper Fig. 5: ranges of freedom): every corner of a leg's range with the
    others standing, and neighbouring legs swung towards each other as a tripod does, are
    checked by legged_sim's tests. CF stops short of vertical (beyond it the femur crosses
    over the thorax's edge).
  Total mass 4.50 kg. Inertias: solid box / cylinder / sphere of the stated size and mass.
Conventions as MORF: leg frame x away from the body, TC about +z (positive = left backward,
  right forward), CF and FT about -y (positive lifts).
"""

ALPHA_SEG = {
    "1": {"coxa": (0.030, 0.018, 0.15), "femur": (0.100, 0.016, 0.16), "tibia": (0.125, 0.010, 0.06), "foot": (0.014, 0.01)},
    "2": {"coxa": (0.030, 0.018, 0.15), "femur": (0.125, 0.016, 0.17), "tibia": (0.150, 0.010, 0.07), "foot": (0.014, 0.01)},
    "3": {"coxa": (0.030, 0.018, 0.15), "femur": (0.150, 0.016, 0.18), "tibia": (0.185, 0.010, 0.08), "foot": (0.014, 0.01)},
}
ALPHA_MOUNT = {"1": (0.08, 0.085, 0), "2": (-0.01, 0.09, 0), "3": (-0.075, 0.105, 0)}
ALPHA_LIM = {
    "1": {"tc": (D(-15), D(60)), "cf": (D(-40), D(80)), "ft": (D(-130), 0.0)},
    "2": {"tc": (D(20), D(20)), "cf": (D(-50), D(80)), "ft": (D(-140), 0.0)},
    "3": {"tc": (D(60), D(-15)), "cf": (D(-50), D(80)), "ft": (D(-140), 0.0)},
}
# initial pose per position: TC (forward +), CF; FT solved so that every sole is at ALPHA_SOLE_Z
ALPHA_POSE = {"1": (D(40), D(5)), "2": (D(0), D(15)), "3": (D(-35), D(15))}
ALPHA_SOLE_Z = -0.12


def alpha():
    u = Urdf("alpha", ALPHA_HEADER)
    thorax = (0.20, 0.16, 0.07)
    u.link("base_link", 1.5, (0, 0, 0), box_inertia(1.5, *thorax), [((0, 0, 0), (0, 0, 0), boxg(*thorax))])
    abdomen = (0.18, 0.19, 0.06)
    u.joint("abdomen_fixed", "fixed", "base_link", "abdomen", (-0.18, 0, 0.01), (0, 0, 0),
            comment="the paper's extra body joint, kept fixed")
    u.link("abdomen", 0.6, (0, 0, 0), box_inertia(0.6, *abdomen), [((0, 0, 0), (0, 0, 0), boxg(*abdomen))])
    for side, s, sy in (("left", "L", 1), ("right", "R", -1)):
        for k in "123":
            mx, my, mz = ALPHA_MOUNT[k]
            insect_leg(u, f"{s}{k}", side, (mx, sy * my, mz), ALPHA_SEG[k], ALPHA_LIM[k], 6.0, 6.6)
    u.write(os.path.join(ROBOTS, "alpha", "alpha.urdf"))
    for k in "123":
        seg = ALPHA_SEG[k]
        tc, cf = ALPHA_POSE[k]
        lf, lt, fr = seg["femur"][0], seg["tibia"][0], seg["foot"][0]
        # sole z = lf sin cf + lt sin(cf + ft) - fr
        s = (ALPHA_SOLE_Z + fr - lf * math.sin(cf)) / lt
        ft = math.asin(max(-1.0, min(1.0, s))) - cf
        x, y, z = insect_foot(seg, ALPHA_MOUNT[k], (tc, cf, ft), "left")
        print(f"  alpha leg {k}: tc_fwd {tc:.4f} cf {cf:.4f} ft {ft:.4f} -> foot x {x:.4f} y {y:.4f} sole {z - fr:.4f}")


# ---------------------------------------------------------------------------------------------
# Laikago
LAIKAGO_HEADER = """
Unitree Laikago, written for this project from Unitree's published numbers. Z up, x forward.
Legs LF RF LH RH (left front, right front, left hind, right hind), joints hip (abduction, about
x), thigh and calf (about y).
Published: trunk 0.5616 x 0.172 x 0.1875 m, 13.733 kg; hip 1.096 kg, thigh 1.528 kg,
  calf 0.241 kg, foot 0.06 kg; thigh and calf 0.25 m; thigh offset 0.037 m; hips at
  x = +-0.21935 m, y = +-0.0875 m. Limits: hip -50..60 deg, thigh -30..225 deg, calf
  -159..-35 deg. Torque 18.954 N m (hip), 40 N m (thigh, calf); velocity 27 rad/s (hip),
  12.794 rad/s (thigh, calf): our reading of "27 / 12.794".
Chosen: hip -50..60 deg is taken as inward..outward, so the right legs' hip range is
  mirrored (-60..50 deg); hip link a cylinder r = 0.045 m, 0.08 m long along x; thigh a
  box 0.25 x 0.045 x 0.05 m along -z; calf a rod r = 0.015 m; foot sphere r = 0.025 m.
  Collision: trunk box, thigh and calf capsules, foot spheres (hip links have none).
  Inertias: solid box / cylinder / sphere of the stated size and mass. Total 25.433 kg.
Conventions: hip positive moves the foot to +y (left legs outward: left_mirror_signs -1 for
  hip), thigh positive moves the foot backward, calf negative folds the knee (knee behind).
"""


def laikago():
    u = Urdf("laikago", LAIKAGO_HEADER)
    trunk = (0.5616, 0.172, 0.1875)
    u.link("base_link", 13.733, (0, 0, 0), box_inertia(13.733, *trunk), [((0, 0, 0), (0, 0, 0), boxg(*trunk))])
    for leg, sx, sy in (("LF", 1, 1), ("RF", 1, -1), ("LH", -1, 1), ("RH", -1, -1)):
        p = leg.lower()
        hip = (D(-50), D(60)) if sy > 0 else (D(-60), D(50))
        u.joint(f"{p}_hip", "revolute", "base_link", f"{p}_hip_link", (sx * 0.21935, sy * 0.0875, 0), (0, 0, 0),
                (1, 0, 0), (*hip, 18.954, 27.0))
        u.link(f"{p}_hip_link", 1.096, (0, 0, 0), rod_inertia(1.096, 0.045, 0.08, "x"), [])
        u.joint(f"{p}_thigh", "revolute", f"{p}_hip_link", f"{p}_thigh_link", (0, sy * 0.037, 0), (0, 0, 0),
                (0, 1, 0), (D(-30), D(225), 40.0, 12.794))
        u.link(f"{p}_thigh_link", 1.528, (0, 0, -0.125), box_inertia(1.528, 0.045, 0.05, 0.25),
               [((0, 0, -0.125), (0, 0, 0), capsule(0.022, 0.25))])
        u.joint(f"{p}_calf", "revolute", f"{p}_thigh_link", f"{p}_calf_link", (0, 0, -0.25), (0, 0, 0),
                (0, 1, 0), (D(-159), D(-35), 40.0, 12.794))
        u.link(f"{p}_calf_link", 0.241, (0, 0, -0.125), rod_inertia(0.241, 0.015, 0.25, "z"),
               [((0, 0, -0.125), (0, 0, 0), capsule(0.015, 0.25))])
        u.joint(f"{p}_foot_fixed", "fixed", f"{p}_calf_link", f"{p}_foot", (0, 0, -0.25), (0, 0, 0))
        u.link(f"{p}_foot", 0.06, (0, 0, 0), sphere_inertia(0.06, 0.025), [((0, 0, 0), (0, 0, 0), sphere(0.025))])
    u.write(os.path.join(ROBOTS, "laikago", "laikago.urdf"))


if __name__ == "__main__":
    morf()
    alpha()
    laikago()
