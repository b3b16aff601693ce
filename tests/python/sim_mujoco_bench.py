#!/usr/bin/env python3
"""MuJoCo side of legged_sim's benchmark: the SAME URDF, the same servo model (position servo
kp/kd, torque limit, target rate limit) and the same open-loop joint targets as the rapier run.

Called by `cargo bench -p legged_sim` (nodes/simulation/legged_sim/benches/episodes.rs) with a JSON job
file that the bench writes:

    {"urdf": ".../morf.urdf", "base_link": "base_link", "control_hz": 60, "settle_ticks": 15,
     "base_z_m": 0.1037, "joints": ["l1_tc", ...], "initial_rad": [...], "targets_rad": [[...], ...],
     "kp": [...], "kd": [...], "torque_nm": [...], "speed_rad_s": [...], "armature_kg_m2": [...],
     "friction": 0.9,
     "feet": ["l1_foot", ...], "dts": [0.004166, 0.008333], "repeats": 5, "quick": false}

and prints one JSON object: per physics dt, the median wall time of a whole episode (settle
included) run in C by mujoco.rollout (the rate-limited servo commands depend on the targets
only, so they are precomputed per physics step), the real-time factor of episodes rolled out
in parallel on all cores, the mj_step rate alone, and the distance walked along x. Needs only `mujoco` and `numpy` (see
sim_requirements.txt). With "quick": true only the serial episodes are timed (the others
null). The model is built by mujoco_robot.py (MuJoCo's own URDF importer, plus what a URDF
cannot say: a floor, a free joint on the base, position servos, damping, collision filtering),
the same as the sim-to-sim replay's.

The torque-speed envelope of the Rust servo model (torque falling to 0 at the no-load speed)
is not reproduced here: only the stall-torque limit (actuator force range).
"""

import json
import statistics
import sys
import time

import os

import mujoco
import numpy as np
from mujoco import rollout

from mujoco_robot import build


def run(job, dt):
    spec, model = build(job, dt)
    data = mujoco.MjData(model)
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in job["joints"]])
    initial = np.array(job["initial_rad"])
    data.qpos[qadr] = initial
    mujoco.mj_forward(model, data)
    substeps = max(1, round(1.0 / (job["control_hz"] * dt)))
    speed = np.array(job["speed_rad_s"]) * dt
    lo = model.jnt_range[[model.joint(n).id for n in job["joints"]], 0]
    hi = model.jnt_range[[model.joint(n).id for n in job["joints"]], 1]
    targets = [initial] * job["settle_ticks"] + [np.array(t) for t in job["targets_rad"]]
    # The servo command (target rate-limited per physics step, clamped to the limits) depends
    # on the targets only, so it is computed before the timed loop, as one row per step.
    commands = np.empty((len(targets) * substeps, len(initial)))
    command = initial.copy()
    for tick, target in enumerate(targets):
        for k in range(substeps):
            command = np.clip(command + np.clip(target - command, -speed, speed), lo, hi)
            commands[tick * substeps + k] = command
    settle_steps = job["settle_ticks"] * substeps
    spec_full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec_full))
    mujoco.mj_getState(model, data, state0, spec_full)
    control = commands[None]
    # Single-threaded episode in C (mujoco.rollout): no Python in the step loop.
    start = time.perf_counter()
    states, _ = rollout.rollout(model, data, state0, control)
    wall = time.perf_counter() - start
    x0, x1, z1 = states[0, settle_steps - 1, 1], states[0, -1, 1], states[0, -1, 3]
    steps = len(commands)
    return wall, steps, float(x1 - x0), float(z1), model, data, state0, control


def parallel_rtf(model, state0, control, dt, threads):
    datas = [mujoco.MjData(model) for _ in range(threads)]
    nbatch = 4 * threads
    init = np.tile(state0, (nbatch, 1))
    rollout.rollout(model, datas, init, control, persistent_pool=True)  # warm the pool
    start = time.perf_counter()
    rollout.rollout(model, datas, init, control, persistent_pool=True)
    wall = time.perf_counter() - start
    return nbatch * control.shape[1] * dt / wall


def step_rate(model, data, seconds=0.5):
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(200):
            mujoco.mj_step(model, data)
        n += 200
    return n / (time.perf_counter() - start)


def main():
    job = json.load(open(sys.argv[1]))
    out = {"mujoco_version": mujoco.__version__, "runs": []}
    threads = os.cpu_count() or 1
    # "quick": serial episodes only (the paired rounds of the Rust bench).
    quick = job.get("quick", False)
    for dt in job["dts"]:
        walls = []
        for _ in range(job.get("repeats", 5)):
            wall, steps, distance, z, model, data, state0, control = run(job, dt)
            walls.append(wall)
        wall = statistics.median(walls)  # median of N, as the Rust side
        sim_s = steps * dt
        out["runs"].append(
            {
                "dt_s": dt,
                "episode_wall_s": wall,
                "steps_per_s": steps / wall,
                "mj_step_per_s": None if quick else step_rate(model, data),
                "real_time_factor": sim_s / wall,
                "real_time_factor_all_cores": None if quick else parallel_rtf(model, state0, control, dt, threads),
                "threads": threads,
                "distance_m": distance,
                "final_body_z_m": z,
            }
        )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
