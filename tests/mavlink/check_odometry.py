#!/usr/bin/env python3
"""Decodes what `rio run --mavlink` sends with pymavlink (an independent MAVLink
implementation) and checks it against the run's output folder.

    python3 tests/mavlink/check_odometry.py [--rio target/debug/rio]

Simulates a short random flight (`rio simulate`), runs `rio run DIR --mavlink
udp:127.0.0.1:PORT --mavlink-pace fast` while listening on PORT, parses every datagram
with pymavlink's MAVLink 2 parser (CRC and CRC_EXTRA checked; a bad packet raises), and
compares each ODOMETRY with the estimate of the same time in trajectory.tum / states.csv
and the gyro sample in imu.csv, converted with the formulas of docs/flight-stack.md,
written out again here (not shared with the Rust code). Exits non-zero on any mismatch.
"""

import argparse
import csv
import math
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time

from pymavlink.dialects.v20 import common as mavlink2

# MAVLink enum values, by name from pymavlink.
LOCAL_FRD = mavlink2.MAV_FRAME_LOCAL_FRD
LOCAL_NED = mavlink2.MAV_FRAME_LOCAL_NED
BODY_FRD = mavlink2.MAV_FRAME_BODY_FRD
VIO = mavlink2.MAV_ESTIMATOR_TYPE_VIO

RATE_HZ = 50.0
SYSID = 7

SHORT_FLIGHT = 'scenario = "random"\n[random_flight]\nflight_s = 8\n'


def quat_to_matrix(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def matvec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


# Our world is taken as ENU; NED = (y, x, -z). Our body is FLU; FRD = (x, -y, -z).
R_NED_ENU = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]
R_FLU_FRD = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]


def rotation_angle(a, b):
    """Angle of a^T b, rad."""
    m = matmul(transpose(a), b)
    c = (m[0][0] + m[1][1] + m[2][2] - 1) / 2
    return math.acos(max(-1.0, min(1.0, c)))


def read_tum(path):
    out = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            t, x, y, z, qx, qy, qz, qw = line.split()
            out[to_usec(t)] = ([float(x), float(y), float(z)], [float(qw), float(qx), float(qy), float(qz)])
    return out


def to_usec(text):
    """Seconds with up to nine decimals (exactly, like the Rust side) to integer microseconds."""
    whole, _, frac = text.partition(".")
    sign = -1 if whole.startswith("-") else 1
    ns = abs(int(whole)) * 1_000_000_000 + int((frac + "000000000")[:9])
    return sign * ns // 1000


def read_csv(path, key="t"):
    with open(path) as f:
        return {to_usec(row[key]): row for row in csv.DictReader(f)}


def listen(sock, packets, stop):
    while not stop.is_set():
        try:
            data, _ = sock.recvfrom(65535)
        except socket.timeout:
            continue
        packets.append(data)


def run_check(description, check, prefix):
    """Parses --rio and --keep and calls check(args, work) in --keep or a temporary folder."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--rio", default="target/debug/rio")
    ap.add_argument("--keep", help="write the flight and the runs here and keep them")
    args = ap.parse_args()
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
        check(args, args.keep)
    else:
        with tempfile.TemporaryDirectory(prefix=prefix) as work:
            check(args, work)


def main():
    run_check(__doc__.split("\n")[0], check_bridge, "rio-mavlink-")


def check_bridge(args, work):
    flight, run_out = os.path.join(work, "flight"), os.path.join(work, "run")
    cfg = os.path.join(work, "short.toml")
    with open(cfg, "w") as f:
        f.write(SHORT_FLIGHT)
    subprocess.run([args.rio, "simulate", "--out", flight, "--config", cfg], check=True, stdout=subprocess.DEVNULL)

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.05)
    port = sock.getsockname()[1]
    packets, stop = [], threading.Event()
    listener = threading.Thread(target=listen, args=(sock, packets, stop))
    listener.start()
    began = time.monotonic()
    cmd = [args.rio, "run", flight, "--out", run_out, "--mavlink", f"udp:127.0.0.1:{port}",
           "--mavlink-pace", "fast", "--mavlink-rate", str(RATE_HZ), "--mavlink-sysid", str(SYSID)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - began
    time.sleep(0.3)  # let the last datagrams arrive
    stop.set()
    listener.join()
    if proc.returncode != 0:
        sys.exit(f"rio run failed ({proc.returncode}): {proc.stderr}")
    line = [l for l in proc.stdout.splitlines() if l.startswith("mavlink:")]
    print(line[0] if line else "(no mavlink line in the output)")

    # Decode: one packet per datagram; pymavlink raises on a bad CRC or a truncated packet.
    mav = mavlink2.MAVLink(None)
    mav.robust_parsing = False
    decoded, errors = [], 0
    for data in packets:
        try:
            msgs = mav.parse_buffer(data) or []
        except mavlink2.MAVError as e:
            errors += 1
            print("decode error:", e)
            continue
        if len(msgs) != 1:
            errors += 1
            continue
        decoded.append((msgs[0], len(data)))
    odometry = [(m, n) for m, n in decoded if m.get_type() == "ODOMETRY"]
    heartbeats = [m for m, _ in decoded if m.get_type() == "HEARTBEAT"]

    failures = []

    def check(ok, what):
        if not ok:
            failures.append(what)

    # Bad options are usage errors (exit 2) that name what is wrong, before anything runs.
    for bad, needle in (
        (["--mavlink", "tcp:127.0.0.1:5760"], "unsupported transport 'tcp'"),
        (["--mavlink", "udp:127.0.0.1"], "expected udp:HOST:PORT"),
        (["--mavlink", "udp:127.0.0.1:99999"], "the port '99999'"),
        (["--mavlink", f"udp:127.0.0.1:{port}", "--mavlink-rate", "0"], "'0' is not a rate"),
        (["--mavlink-pace", "fast"], "--mavlink"),
    ):
        r = subprocess.run([args.rio, "run", flight, "--out", run_out + "-bad"] + bad, capture_output=True, text=True)
        check(r.returncode == 2 and needle in r.stderr, f"{bad}: exit {r.returncode}, stderr {r.stderr.strip()!r}")

    check(errors == 0, f"{errors} of {len(packets)} datagrams did not decode")
    check(len(odometry) > 100, f"only {len(odometry)} ODOMETRY messages")
    for m, _ in decoded:
        check(m.get_srcSystem() == SYSID, f"system id {m.get_srcSystem()}")
        check(m.get_srcComponent() == mavlink2.MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY, "component id")
    seqs = [m.get_seq() for m, _ in decoded]
    check(all((b - a) % 256 == 1 for a, b in zip(seqs, seqs[1:])), "sequence numbers not consecutive")
    for h in heartbeats:
        check(h.type == mavlink2.MAV_TYPE_ONBOARD_CONTROLLER and h.autopilot == mavlink2.MAV_AUTOPILOT_INVALID,
              "heartbeat type/autopilot")

    traj = read_tum(os.path.join(run_out, "trajectory.tum"))
    states = read_csv(os.path.join(run_out, "states.csv"))
    imu = read_csv(os.path.join(flight, "imu.csv"))
    max_dp = max_dq = max_dv = max_dw = max_dvar = max_dvcov = 0.0
    for m, _ in odometry:
        check(m.frame_id == LOCAL_FRD and m.child_frame_id == BODY_FRD, f"frames {m.frame_id}/{m.child_frame_id}")
        check(m.estimator_type == VIO, "estimator_type")
        check(1 <= m.quality <= 100, f"quality {m.quality}")
        if m.time_usec not in traj:
            check(False, f"ODOMETRY at {m.time_usec} us has no estimate")
            continue
        p_w, q_wi = traj[m.time_usec]
        st = states[m.time_usec]
        # Position: NED = R_NE p_W.
        p_n = matvec(R_NED_ENU, p_w)
        max_dp = max(max_dp, max(abs(a - b) for a, b in zip(p_n, [m.x, m.y, m.z])))
        # Orientation: R_NF = R_NE R_WI R_IF.
        r_nf = matmul(matmul(R_NED_ENU, quat_to_matrix(*q_wi)), R_FLU_FRD)
        max_dq = max(max_dq, rotation_angle(r_nf, quat_to_matrix(*m.q)))
        # Velocity in body FRD: R_IF R_WI^T v_W.
        v_w = [float(st[k]) for k in ("vx", "vy", "vz")]
        v_f = matvec(R_FLU_FRD, matvec(transpose(quat_to_matrix(*q_wi)), v_w))
        max_dv = max(max_dv, max(abs(a - b) for a, b in zip(v_f, [m.vx, m.vy, m.vz])))
        # Angular rate: R_IF (gyro - b_g).
        g = imu[m.time_usec]
        w = [float(g[k]) - float(st[b]) for k, b in (("wx", "bgx"), ("wy", "bgy"), ("wz", "bgz"))]
        w_f = matvec(R_FLU_FRD, w)
        max_dw = max(max_dw, max(abs(a - b) for a, b in zip(w_f, [m.rollspeed, m.pitchspeed, m.yawspeed])))
        # Pose covariance diagonal: x and y swapped into NED; orientation unchanged.
        want = [float(st[k]) for k in ("var_py", "var_px", "var_pz", "var_theta_x", "var_theta_y", "var_theta_z")]
        got = [m.pose_covariance[i] for i in (0, 6, 11, 15, 18, 20)]
        max_dvar = max(max_dvar, max(abs(a - b) / max(abs(a), 1e-30) for a, b in zip(want, got)))
        check(all(math.isnan(m.velocity_covariance[i]) for i in (15, 18, 20)), "angular-rate covariance not NaN")
        # Velocity covariance in body FRD: R_IF (R_WI^T S_v R_WI + [v_I]x S_theta [v_I]x^T) R_IF.
        r = quat_to_matrix(*q_wi)
        v_i = matvec(transpose(r), v_w)
        sx = [[0, -v_i[2], v_i[1]], [v_i[2], 0, -v_i[0]], [-v_i[1], v_i[0], 0]]
        s_v = [[float(st[f"var_v{a}"]) if i == j else 0.0 for j in range(3)] for i, a in enumerate("xyz")]
        s_t = [[float(st[f"var_theta_{a}"]) if i == j else 0.0 for j in range(3)] for i, a in enumerate("xyz")]
        c_i = [[a + b for a, b in zip(ra, rb)] for ra, rb in zip(
            matmul(matmul(transpose(r), s_v), r), matmul(matmul(sx, s_t), transpose(sx)))]
        c_f = matmul(matmul(R_FLU_FRD, c_i), R_FLU_FRD)
        scale = max(c_f[0][0], c_f[1][1], c_f[2][2])
        for (i, j), k in (((0, 0), 0), ((0, 1), 1), ((0, 2), 2), ((1, 1), 6), ((1, 2), 7), ((2, 2), 11)):
            max_dvcov = max(max_dvcov, abs(c_f[i][j] - m.velocity_covariance[k]) / scale)

    times = [m.time_usec for m, _ in odometry]
    gaps = [b - a for a, b in zip(times, times[1:])]
    span_s = (times[-1] - times[0]) / 1e6 if len(times) > 1 else 0.0
    rate = (len(times) - 1) / span_s if span_s > 0 else 0.0
    check(all(g == 20_000 for g in gaps), f"ODOMETRY spacing not 20 ms: {sorted(set(gaps))[:5]}")
    check(abs(rate - RATE_HZ) < 0.5, f"rate {rate:.2f} Hz")
    check(abs(len(heartbeats) - (span_s + 1)) <= 1.0, f"{len(heartbeats)} heartbeats over {span_s:.1f} s")
    sizes = sorted({n for _, n in odometry})

    # Float32 on the wire: positions of a few metres to ~1e-6 m, rotations to ~1e-7 rad.
    check(max_dp < 1e-5, f"position differs by {max_dp:.3g} m")
    check(max_dq < 1e-6, f"orientation differs by {max_dq:.3g} rad")
    check(max_dv < 1e-5, f"velocity differs by {max_dv:.3g} m/s")
    check(max_dw < 1e-5, f"angular rate differs by {max_dw:.3g} rad/s")
    check(max_dvar < 1e-6, f"pose variance differs by {max_dvar:.3g} (relative)")
    check(max_dvcov < 1e-6, f"velocity covariance differs by {max_dvcov:.3g} (relative to its largest variance)")

    print(f"datagrams {len(packets)}, decoded {len(decoded)} ({errors} errors): "
          f"{len(odometry)} ODOMETRY, {len(heartbeats)} HEARTBEAT")
    print(f"ODOMETRY rate {rate:.2f} Hz of recording time over {span_s:.2f} s; packet bytes {sizes}; "
          f"run + send {wall:.2f} s wall")
    print(f"max differences: position {max_dp:.2e} m, orientation {max_dq:.2e} rad, velocity {max_dv:.2e} m/s, "
          f"rate {max_dw:.2e} rad/s, pose variance {max_dvar:.2e} relative, velocity covariance {max_dvcov:.2e} relative")
    if failures:
        uniq = list(dict.fromkeys(failures))
        sys.exit("FAILED:\n  " + "\n  ".join(uniq[:20]))
    print("ok")


if __name__ == "__main__":
    main()
