"""A robot folder's URDF in MuJoCo, with the same servo model and declared physics as the
project's rapier simulation (nodes/simulation/legged_sim): the one place both MuJoCo scripts build it.

* sim_mujoco_bench.py (the speed benchmark of `cargo bench -p legged_sim`) and
* mujoco_replay.py (the sim-to-sim check of `cpg-rbf sim2sim`)

take a JSON job written by the Rust side (`legged_sim::mujoco::MujocoJob`):

    {"urdf": ".../morf.urdf", "base_link": "base_link", "control_hz": 60, "settle_ticks": 15,
     "base_z_m": 0.0944, "joints": ["l1_tc", ...], "initial_rad": [...],
     "kp": [...], "kd": [...], "torque_nm": [...], "no_load_rad_s": [...], "speed_rad_s": [...],
     "armature_kg_m2": [...], "friction": 0.9, "joint_damping_nm_s_per_rad": 0.1,
     "base_angular_damping_nm_s_per_rad": 0.1, "contact_distance_m": 0.001,
     "leg_distance_margin_m": 0.04,
     "leg_of_body": {"l1_coxa": 0, ...}, "feet": ["l1_foot", ...], "body_links": ["base_link"]}

What a URDF cannot say is added here: a floor, a free joint on the base, position servos
(gain kp, damping kd, stall torque), the joints' and the base's viscous damping, the servos'
armature, and collision filtering as in rapier (legs collide with the floor and with other
legs; not with their own leg or the body). Fixed joints are not fused, so every foot link
keeps its own body. Needs only `mujoco` and `numpy` (sim_requirements.txt).
"""

import mujoco
import numpy as np

FLOOR_BIT = 1 << 30


def build(job, dt):
    """The compiled model at physics step `dt` (s); returns (spec, model)."""
    spec = mujoco.MjSpec.from_file(job["urdf"])
    spec.compiler.fusestatic = False
    spec.option.timestep = dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0, 0, -9.81]
    base = spec.body(job["base_link"])
    if base is None:
        raise SystemExit(f"no body {job['base_link']} in {job['urdf']}")
    # The URDF importer makes the root link a child of the world: give it a free joint.
    base.add_freejoint()
    base.pos = [0, 0, job["base_z_m"]]
    friction = [job["friction"], 0.005, 0.0001]
    # The floor reports contacts up to contact_distance_m away (margin) without acting on
    # them before they touch (gap = margin): "touching" as the rapier side defines it.
    touch = job.get("contact_distance_m", 0.0)
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[50, 50, 0.1],
        friction=friction,
        margin=touch,
        gap=touch,
    )
    for g in spec.geoms:
        g.friction = friction
        g.condim = 3
    for name, kp, kd, tau, arm in zip(job["joints"], job["kp"], job["kd"], job["torque_nm"], job["armature_kg_m2"]):
        spec.joint(name).armature = arm
        a = spec.add_actuator()
        a.name = name + "_servo"
        a.target = name
        a.trntype = mujoco.mjtTrn.mjTRN_JOINT
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        a.gainprm[0] = kp
        a.biasprm[0:3] = [0, -kp, -kd]
        a.forcelimited = True
        a.forcerange = [-tau, tau]
    model = spec.compile()
    for name in job["joints"]:
        model.dof_damping[model.jnt_dofadr[model.joint(name).id]] = job.get(
            "joint_damping_nm_s_per_rad", 0.0
        )
    # The free base: no damping on its translation, the declared damping on its rotation.
    free = model.jnt_dofadr[model.body_jntadr[model.body(job["base_link"]).id]]
    model.dof_damping[free : free + 3] = 0.0
    model.dof_damping[free + 3 : free + 6] = job.get("base_angular_damping_nm_s_per_rad", 0.0)
    assign_collision_bits(model, job)
    return spec, model


def assign_collision_bits(model, job):
    """Floor: collides with everything. Body geoms: bit 0, with the floor and the legs. Leg k
    geoms: bit k+1, with the floor, the body and the other legs. MuJoCo leaves out a body
    and its parent (a leg's first link and the body), as rapier's joints do."""
    nlegs = max(job["leg_of_body"].values()) + 1
    all_legs = sum(1 << (k + 1) for k in range(nlegs))
    for g, leg in enumerate(leg_of_geom(model, job)):
        if model.geom_bodyid[g] == 0:  # floor
            model.geom_contype[g] = FLOOR_BIT
            model.geom_conaffinity[g] = FLOOR_BIT | 1 | all_legs
            continue
        if leg < 0:
            model.geom_contype[g] = 1
            model.geom_conaffinity[g] = FLOOR_BIT | all_legs
        else:
            own = 1 << (leg + 1)
            model.geom_contype[g] = own
            model.geom_conaffinity[g] = FLOOR_BIT | 1 | (all_legs & ~own)


def leg_of_geom(model, job):
    """Per geom: the index of the leg its body belongs to, -1 for the floor and the body."""
    legs = job["leg_of_body"]
    return [
        legs.get(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g]), -1)
        for g in range(model.ngeom)
    ]


def leg_geom_pairs(model, job):
    """The pairs of geoms of two different legs (the leg-to-leg distance's candidates)."""
    leg = leg_of_geom(model, job)
    return [
        (a, b)
        for a in range(model.ngeom)
        for b in range(a + 1, model.ngeom)
        if leg[a] >= 0 and leg[b] >= 0 and leg[a] != leg[b]
    ]


def joint_indices(model, job):
    """qpos and dof addresses and ranges (lower, upper) of the job's joints, in job order."""
    ids = [model.joint(n).id for n in job["joints"]]
    qadr = np.array([model.jnt_qposadr[i] for i in ids])
    vadr = np.array([model.jnt_dofadr[i] for i in ids])
    return qadr, vadr, model.jnt_range[ids, 0].copy(), model.jnt_range[ids, 1].copy()


def standing_data(model, job):
    """MjData in the initial static pose, forward kinematics done."""
    data = mujoco.MjData(model)
    qadr, _, _, _ = joint_indices(model, job)
    data.qpos[qadr] = np.array(job["initial_rad"])
    mujoco.mj_forward(model, data)
    return data


def rate_limit(command, target, max_step, lower, upper):
    """The servo command one physics step later: towards the target by at most `max_step`,
    inside the joint range."""
    return np.clip(command + np.clip(target - command, -max_step, max_step), lower, upper)


def available_torque(job, push, velocity):
    """The torque-speed envelope of the rapier servo model: in the direction of motion the
    torque falls linearly from the stall torque to 0 at the no-load speed; braking gets the
    stall torque."""
    tau = np.array(job["torque_nm"])
    no_load = np.array(job["no_load_rad_s"])
    along = push * velocity > 0
    return np.where(along, tau * np.clip(1.0 - np.abs(velocity) / no_load, 0.0, None), tau)
