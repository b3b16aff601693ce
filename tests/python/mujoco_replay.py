#!/usr/bin/env python3
"""MuJoCo side of `cpg-rbf sim2sim`: replays recorded joint targets open loop on the same URDF
and servo model as the project's rapier simulation and records, per control tick, what the
gait report needs. The Rust side scores the trace with the same code as a rapier episode.

    python3 mujoco_replay.py job.json > trace.json

The job (see mujoco_robot.py) has, besides the model, "physics_dt_s", "flip_tilt_rad" and
"episodes": [{"seed": 3, "targets_rad": [[...per joint...], ... one row per tick]}]. Output:

    {"mujoco_version": "...", "episodes": [{"seed": 3, "ticks": N, "flipped_at_s": null,
      "body_position_m": [[x, y, z], ...], "body_rpy_rad": [[r, p, y], ...],
      "foot_in_contact": [[bool per foot], ...], "foot_velocity_m_s": [[[vx, vy, vz] per foot], ...],
      "body_ground_contact": [bool, ...], "power_w": [...], "joint_rate_limited": [[bool per joint], ...],
      "min_leg_distance_m": [m or null, ...], "legs_touching": [bool, ...]}]}

The servo per physics step: the command moves towards the tick's target at most at the speed
limit, inside the joint range (a joint is "rate-limited" in a tick when the command has not
reached the target by its end); MuJoCo's position actuator (implicit, kp and kd) holds it with
its force range set to the torque-speed envelope at the joint's present speed, as rapier's
motor does. A foot or the body touches the floor when a contact is at most
"contact_distance_m" away. The leg-to-leg distance is the smallest distance between geoms of
two different legs (null when none is within "leg_distance_margin_m"); they touch, as a
foot touches the floor, at most "contact_distance_m" apart. Episodes end
early when the body tilts beyond "flip_tilt_rad".
"""

import json
import math
import sys

import mujoco
import numpy as np

import mujoco_robot as mr


def rpy_of(q):
    """Roll, pitch, yaw (ZYX) of a unit quaternion (w, x, y, z), as nalgebra's euler_angles."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return [roll, pitch, yaw]


def tilt_of(q):
    """Angle between the body's up axis and the world's, rad."""
    _, x, y, _ = q
    return math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y))))


def replay(model, job, targets):
    dt = model.opt.timestep
    substeps = max(1, round(1.0 / (job["control_hz"] * dt)))
    qadr, vadr, lower, upper = mr.joint_indices(model, job)
    kp, kd = np.array(job["kp"]), np.array(job["kd"])
    max_step = np.array(job["speed_rad_s"]) * dt
    data = mr.standing_data(model, job)
    base = model.body(job["base_link"]).id
    feet = [model.body(f).id for f in job["feet"]]
    foot_radius = np.array(job["foot_radius_m"])
    body_bodies = {model.body(b).id for b in job["body_links"]}
    floor = model.geom("floor").id
    leg_pairs = mr.leg_geom_pairs(model, job)
    leg_margin = job.get("leg_distance_margin_m", 0.0)
    touch = job.get("contact_distance_m", 0.0)
    command = np.array(job["initial_rad"], dtype=float)
    out = {k: [] for k in ("body_position_m", "body_rpy_rad", "foot_in_contact", "foot_velocity_m_s",
                           "body_ground_contact", "power_w", "joint_rate_limited",
                           "min_leg_distance_m", "legs_touching")}
    flipped_at = None
    jacp = np.zeros((3, model.nv))
    rows = [command.copy()] * job["settle_ticks"] + [np.array(t, dtype=float) for t in targets]
    for tick, target in enumerate(rows):
        for _ in range(substeps):
            command = mr.rate_limit(command, target, max_step, lower, upper)
            q, w = data.qpos[qadr], data.qvel[vadr]
            avail = mr.available_torque(job, kp * (command - q) - kd * w, w)
            model.actuator_forcerange[:, 0] = -avail
            model.actuator_forcerange[:, 1] = avail
            data.ctrl[:] = command
            mujoco.mj_step(model, data)
        if tick < job["settle_ticks"]:
            continue
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            flipped_at = (tick + 1 - job["settle_ticks"]) / job["control_hz"]
            break
        quat = data.xquat[base].copy()
        foot_touch = [False] * len(feet)
        body_touch = False
        n = data.ncon
        for dist, g1, g2 in zip(data.contact.dist[:n], data.contact.geom1[:n], data.contact.geom2[:n]):
            if dist > touch or floor not in (g1, g2):
                continue
            other = model.geom_bodyid[g2 if g1 == floor else g1]
            if other in body_bodies:
                body_touch = True
            elif other in feet:
                foot_touch[feet.index(other)] = True
        velocities = []
        for f, r in zip(feet, foot_radius):
            point = data.xpos[f] - np.array([0.0, 0.0, r])
            mujoco.mj_jac(model, data, jacp, None, point, f)
            velocities.append((jacp @ data.qvel).tolist())
        power = float(np.sum(np.abs(data.actuator_force * data.qvel[vadr])))
        out["body_position_m"].append(data.xpos[base].tolist())
        out["body_rpy_rad"].append(rpy_of(quat))
        out["foot_in_contact"].append(foot_touch)
        out["foot_velocity_m_s"].append(velocities)
        out["body_ground_contact"].append(body_touch)
        out["power_w"].append(power)
        # mj_geomDistance returns its bound for shapes farther apart (0.1 ms a tick for
        # Alpha's 240 pairs).
        leg_distance = min(
            (mujoco.mj_geomDistance(model, data, a, b, leg_margin, None) for a, b in leg_pairs),
            default=leg_margin,
        )
        out["min_leg_distance_m"].append(float(leg_distance) if leg_distance < leg_margin else None)
        out["legs_touching"].append(bool(leg_distance <= touch))
        # Rate-limited: the command has not reached the target by the end of the tick,
        # whatever the physics step (as the rapier side counts it).
        out["joint_rate_limited"].append((np.abs(target - command) > 1e-9).tolist())
        if tilt_of(quat) > job["flip_tilt_rad"]:
            flipped_at = (tick + 1 - job["settle_ticks"]) / job["control_hz"]
            break
    out["ticks"] = len(out["power_w"])
    out["flipped_at_s"] = flipped_at
    return out


def main():
    job = json.load(open(sys.argv[1]))
    _, model = mr.build(job, job["physics_dt_s"])
    episodes = []
    for e in job["episodes"]:
        r = replay(model, job, e["targets_rad"])
        r["seed"] = e["seed"]
        episodes.append(r)
    print(json.dumps({"mujoco_version": mujoco.__version__, "episodes": episodes}))


if __name__ == "__main__":
    main()
