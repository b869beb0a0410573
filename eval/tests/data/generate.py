#!/usr/bin/env python3
"""Generates the two TUM pairs used by eval/tests/eval_vs_evo.rs (run once; outputs are checked in).

pair_a: figure-eight at 10 Hz truth, estimate at 20 Hz offset by +3 ms, with a fixed SE(3)
        offset, linear drift and noise.
pair_b: helix at Unix-epoch times (1.7e9 s), truth 15 Hz, estimate 30 Hz offset by -4 ms,
        starting late and ending early, with yaw drift, an offset and noise.
The estimate is denser than the truth so evo (which matches the shorter trajectory's poses to
the longer one) matches each truth pose to its nearest estimate, as our evaluator does.
"""
import numpy as np


def rotvec_to_quat(rv):
    th = np.linalg.norm(rv)
    if th < 1e-12:
        return np.array([rv[0] / 2, rv[1] / 2, rv[2] / 2, 1.0])
    a = rv / th
    s = np.sin(th / 2)
    return np.array([a[0] * s, a[1] * s, a[2] * s, np.cos(th / 2)])


def qmul(a, b):  # xyzw Hamilton
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ])


def qrot(q, v):
    p = np.array([v[0], v[1], v[2], 0.0])
    qc = np.array([-q[0], -q[1], -q[2], q[3]])
    return qmul(qmul(q, p), qc)[:3]


def ypr_quat(yaw, pitch, roll):
    qz = rotvec_to_quat(np.array([0, 0, yaw]))
    qy = rotvec_to_quat(np.array([0, pitch, 0]))
    qx = rotvec_to_quat(np.array([roll, 0, 0]))
    return qmul(qmul(qz, qy), qx)


def fig8(t):
    p = np.array([3 * np.sin(0.2 * t), 2 * np.sin(0.4 * t), 1.5 + 0.3 * np.sin(0.3 * t)])
    q = ypr_quat(0.2 * t, 0.1 * np.sin(0.5 * t), 0.08 * np.cos(0.7 * t))
    return p, q


def helix(t):
    p = np.array([2 * np.cos(0.3 * t), 2 * np.sin(0.3 * t), 0.5 + 0.05 * t])
    q = ypr_quat(0.3 * t + 1.0, 0.05 * np.sin(t), -0.05 * np.cos(0.6 * t))
    return p, q


def write(path, rows):
    with open(path, "w") as f:
        f.write("# t x y z qx qy qz qw\n")
        for t_ns, p, q in rows:
            if q[3] < 0:
                q = -q
            f.write("%d.%09d %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n"
                    % (t_ns // 10**9, t_ns % 10**9, *p, *q))


def make(name, traj, t0_ns, dur, gt_hz, est_hz, est_off, start_late, end_early,
         off_rv, off_t, drift, yaw_drift, noise, seed):
    rng = np.random.default_rng(seed)
    gt = []
    n = int(dur * gt_hz)
    for i in range(n + 1):
        dt_ns = int(round(i * 1e9 / gt_hz))
        p, q = traj(dt_ns * 1e-9)
        gt.append((t0_ns + dt_ns, p, q))
    est = []
    q_off = rotvec_to_quat(np.array(off_rv))
    m = int(dur * est_hz)
    for i in range(m + 1):
        dt_ns = int(round(i * 1e9 / est_hz + est_off * 1e9))
        s = dt_ns * 1e-9
        if s < start_late or s > dur - end_early:
            continue
        p, q = traj(s)
        p = p + drift * s + rng.normal(0, noise, 3)
        q = qmul(rotvec_to_quat(np.array([0, 0, yaw_drift * s])), q)
        q = qmul(q, rotvec_to_quat(rng.normal(0, noise, 3)))
        # The estimator's world differs from the truth's by a fixed SE(3) offset.
        p = qrot(q_off, p) + np.array(off_t)
        q = qmul(q_off, q)
        est.append((t0_ns + dt_ns, p, q))
    write(name + "_gt.tum", gt)
    write(name + "_est.tum", est)


make("pair_a", fig8, 1_000_000_000, 30.0, 10, 20, 0.003, 0.0, 0.0,
     [0.02, -0.03, 0.4], [0.5, -0.2, 0.1], np.array([0.004, -0.002, 0.001]), 0.0, 0.01, 1)
make("pair_b", helix, 1_700_000_000_123_456_789, 25.0, 15, 30, -0.004, 1.0, 2.0,
     [0.0, 0.0, -1.2], [-1.0, 2.0, 0.3], np.array([0.002, 0.003, -0.001]), 0.004, 0.02, 2)
