#!/usr/bin/env python3
"""`rio live` end to end, against independent implementations of both of its inputs.

    python3 tests/mavlink/check_live.py [--rio target/debug/rio] [--keep DIR]

Simulates a short random flight (`rio simulate`) and replays it in real time, as a drone
would deliver it:

- the radar scans as the TI mmWave SDK 3.x out-of-box demo's UART data port sends them,
  encoded here from TI's documentation of the format ("Understanding UART Data Output
  Format", mmWave SDK 3.x: the 40-byte frame header, TLV 1 detected points and TLV 7 side
  info, the packet padded to 32 bytes; TI's axes x right, y boresight, z up), written
  through a pseudo-terminal at the demo's 921600 baud, each frame `LATENCY_MS` after its
  measurement;
- the IMU as an autopilot sends it: pymavlink HIGHRES_IMU (FRD body frame, stamped on the
  autopilot's clock, which here starts `CLOCK_OFFSET_S` after the host's) at 200 Hz over
  loopback UDP, answering `rio live`'s TIMESYNC requests.

`rio live` sends ODOMETRY back over UDP, decoded here with pymavlink, and stops on SIGINT,
writing its output folder. Checks: the ODOMETRY poses match `rio run` on the same flight
(started, like `rio live`, without ground truth) at the same autopilot times to within the
runs' own uncertainty: |p_live − p_batch| ≤ SIGMAS · sqrt(2 tr P_batch) at every time, P_batch
the batch run's position covariance. The two runs cannot be equal: a live scan's stamp is
its receive time less the configured latency, which differs from the recording's by the
pty's transport and the scheduling (about 2 ms here), enough for a scan at the start to
fall on the other side of the first rest and start the trails one scan apart; and the
ODOMETRY is predicted through the last `[online] max_scan_delay_s` of IMU readings, whose
scans are not yet fused. The clock came from TIMESYNC; the output folder is there.
Then, with corrupt bytes and a pulled cable (half a frame, then half a second of silence),
`rio live` keeps running, warns, and resynchronises. Exits non-zero on a failure.
"""

import math
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import termios
import threading
import time
import tty

from pymavlink.dialects.v20 import common as mavlink2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_odometry import (  # noqa: E402
    R_NED_ENU, listen, matvec, quat_to_matrix, read_csv, read_tum, run_check, transpose)

FLIGHT = 'scenario = "random"\n[random_flight]\nrest_s = 3.0\nhover_s = 1.0\nflight_s = 8.0\n'
LATENCY_MS = 30.0
CLOCK_OFFSET_S = 5.0
SIGMAS = 3.0
RMS_MARGIN_M = 0.03
MAGIC = bytes([2, 1, 4, 3, 6, 5, 8, 7])
SDK_VERSION = 0x03050004
PLATFORM = 0xA1843


def ti_packet(frame_number, points):
    """One data-port packet of (x, y, z, doppler, snr_db) points given in the radar frame
    (x boresight, y left, z up): TI's x = -y, y = x, z = z; velocity = Doppler."""
    tlvs = b""
    if points:
        body = b"".join(struct.pack("<4f", -p[1], p[0], p[2], p[3]) for p in points)
        tlvs += struct.pack("<2I", 1, len(body)) + body
        side = b"".join(struct.pack("<2h", int(round(p[4] * 10)), 0) for p in points)
        tlvs += struct.pack("<2I", 7, len(side)) + side
    n_tlvs = 2 if points else 0
    length = 40 + len(tlvs)
    total = (length + 31) // 32 * 32
    header = MAGIC + struct.pack("<8I", SDK_VERSION, total, PLATFORM, frame_number, 0, len(points), n_tlvs, 0)
    return header + tlvs + bytes(total - length)


def read_flight(folder):
    imu = []
    with open(os.path.join(folder, "imu.csv")) as f:
        next(f)
        for line in f:
            t, ax, ay, az, wx, wy, wz = map(float, line.split(","))
            imu.append((t, (ax, ay, az), (wx, wy, wz)))
    scans = {}
    with open(os.path.join(folder, "radar.csv")) as f:
        next(f)
        for line in f:
            t, x, y, z, d, i = line.split(",")
            scans.setdefault(float(t), []).append((float(x), float(y), float(z), float(d), float(i or 0)))
    return imu, sorted(scans.items())


class Autopilot:
    """Sends HIGHRES_IMU and answers TIMESYNC from one UDP socket."""

    def __init__(self, target_port, clock0):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.target = ("127.0.0.1", target_port)
        self.mav = mavlink2.MAVLink(None, 1, 1)
        self.clock0 = clock0
        self.timesync_replies = 0
        self.interval_requests = 0

    def now_ns(self):
        return int((time.monotonic() - self.clock0 + CLOCK_OFFSET_S) * 1e9)

    def send_imu(self, t, accel, gyro):
        # FLU -> FRD: (x, -y, -z).
        msg = self.mav.highres_imu_encode(int(round((t + CLOCK_OFFSET_S) * 1e6)), accel[0], -accel[1], -accel[2],
                                          gyro[0], -gyro[1], -gyro[2], 0, 0, 0, 0, 0, 0, 20.0, 0x3F)
        self.sock.sendto(msg.pack(self.mav), self.target)

    def answer(self):
        while True:
            try:
                data, peer = self.sock.recvfrom(4096)
            except BlockingIOError:
                return
            parser = mavlink2.MAVLink(None)
            for m in parser.parse_buffer(data) or []:
                if m.get_type() == "TIMESYNC" and m.tc1 == 0:
                    reply = self.mav.timesync_encode(self.now_ns(), m.ts1)
                    self.sock.sendto(reply.pack(self.mav), peer)
                    self.timesync_replies += 1
                elif m.get_type() == "COMMAND_LONG" and m.command == mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL:
                    self.interval_requests += 1


def open_pty():
    master, slave = os.openpty()
    attrs = termios.tcgetattr(slave)
    attrs[4] = attrs[5] = termios.B921600
    termios.tcsetattr(slave, termios.TCSANOW, attrs)
    tty.setraw(master)
    return master, slave, os.ttyname(slave)


BYTES_PER_S = 921600 / 10  # 8N1: ten bits a byte


def write_at_baud(fd, data, chunk=64):
    """Writes `data` as fast as the demo's UART would send it (a pty has no baud rate of its own)."""
    began = time.monotonic()
    for i in range(0, len(data), chunk):
        wait = began + i / BYTES_PER_S - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        os.write(fd, data[i:i + chunk])


def replay(imu, scans, autopilot, master, clock0, faults=None):
    """Real time from clock0, the two devices on threads of their own: the IMU at its stamps,
    each radar frame LATENCY_MS after its scan."""
    t_start = imu[0][0]

    def wait_until(t):
        wait = clock0 + (t - t_start) - time.monotonic()
        if wait > 0:
            time.sleep(wait)

    def radar():
        for k, (t, pts) in enumerate(scans):
            wait_until(t + LATENCY_MS / 1e3)
            packet = ti_packet(1000 + k, pts)
            if faults:
                packet = faults(k, packet)
            if packet:
                write_at_baud(master, packet)

    writer = threading.Thread(target=radar)
    writer.start()
    for t, accel, gyro in imu:
        wait_until(t)
        autopilot.answer()
        autopilot.send_imu(t, accel, gyro)
    writer.join()


def odometry_of(packets):
    mav = mavlink2.MAVLink(None)
    out = []
    for data in packets:
        for m in mav.parse_buffer(data) or []:
            if m.get_type() == "ODOMETRY":
                out.append(m)
    return out


def start_live(rio, pty_path, imu_port, odo_port, calibration, out):
    return subprocess.Popen([rio, "live", "--radar", pty_path, "--imu", f"udp:127.0.0.1:{imu_port}",
                             "--mavlink", f"udp:127.0.0.1:{odo_port}", "--calibration", calibration,
                             "--radar-latency-ms", str(LATENCY_MS), "--out", out],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def free_udp_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def session(args, work, name, faults=None):
    """One live session over the flight; returns (ODOMETRY messages, rio's stdout, stderr, autopilot)."""
    flight = os.path.join(work, "flight")
    imu, scans = read_flight(flight)
    master, slave, pty_path = open_pty()
    imu_port = free_udp_port()
    odo = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    odo.bind(("127.0.0.1", 0))
    odo.settimeout(0.05)
    packets, stop = [], threading.Event()
    listener = threading.Thread(target=listen, args=(odo, packets, stop))
    listener.start()
    out = os.path.join(work, name)
    proc = start_live(args.rio, pty_path, imu_port, odo.getsockname()[1], os.path.join(flight, "calibration.toml"), out)
    time.sleep(0.5)  # the ports open
    if proc.poll() is not None:
        sys.exit(f"rio live exited at once ({proc.returncode}): {proc.stderr.read()}")
    clock0 = time.monotonic()
    autopilot = Autopilot(imu_port, clock0)
    replay(imu, scans, autopilot, master, clock0, faults)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    time.sleep(0.2)
    stop.set()
    listener.join()
    os.close(master)
    os.close(slave)
    with open(os.path.join(work, f"{name}.stderr.txt"), "w") as f:
        f.write(stderr)  # the status lines
    if proc.returncode != 0:
        sys.exit(f"rio live ({name}) failed ({proc.returncode}):\n{stdout}\n{stderr}")
    return odometry_of(packets), stdout, stderr, autopilot


def main():
    run_check(__doc__.split("\n")[0], check, "rio-live-")


def check(args, work):
    flight = os.path.join(work, "flight")
    cfg = os.path.join(work, "flight.toml")
    with open(cfg, "w") as f:
        f.write(FLIGHT)
    subprocess.run([args.rio, "simulate", "--out", flight, "--config", cfg], check=True, stdout=subprocess.DEVNULL)
    # The batch reference starts as `rio live` does: without ground truth (world at the start).
    batch_in = os.path.join(work, "flight-nogt")
    shutil.copytree(flight, batch_in)
    os.remove(os.path.join(batch_in, "groundtruth.tum"))
    subprocess.run([args.rio, "run", batch_in, "--out", os.path.join(work, "batch")], check=True,
                   stdout=subprocess.DEVNULL)
    batch = read_tum(os.path.join(work, "batch", "trajectory.tum"))
    batch_states = read_csv(os.path.join(work, "batch", "states.csv"))
    failures = []

    def expect(ok, what):
        if not ok:
            failures.append(what)

    odometry, stdout, stderr, autopilot = session(args, work, "live")
    print(stdout.strip())
    expect(len(odometry) > 200, f"only {len(odometry)} ODOMETRY messages")
    expect("clock timesync" in stdout, "the clock did not come from TIMESYNC")
    expect(autopilot.timesync_replies > 5, f"{autopilot.timesync_replies} TIMESYNC requests answered")
    expect(os.path.isfile(os.path.join(work, "live", "trajectory.tum")), "no trajectory.tum in the output folder")
    worst, worst_ratio, compared = 0.0, 0.0, 0
    offset_us = int(CLOCK_OFFSET_S * 1e6)
    for m in odometry:
        t = m.time_usec - offset_us  # back to the recording's clock
        if t not in batch:
            continue
        p_n = matvec(R_NED_ENU, batch[t][0])
        d = math.dist(p_n, [m.x, m.y, m.z])
        st = batch_states[t]
        bound = SIGMAS * math.sqrt(2 * sum(float(st[k]) for k in ("var_px", "var_py", "var_pz")))
        worst, worst_ratio = max(worst, d), max(worst_ratio, d / bound)
        compared += 1
    expect(compared > 200, f"only {compared} ODOMETRY messages at the batch run's times")
    # Against the truth, in the frame both runs define at the start (the first pose's
    # position and yaw): live no less accurate than batch, to within RMS_MARGIN_M.
    truth = read_tum(os.path.join(flight, "groundtruth.tum"))
    p0, q0 = truth[min(truth)]
    r0 = quat_to_matrix(*q0)
    yaw = math.atan2(r0[1][0], r0[0][0])
    rz_t = transpose([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])

    def error(p, t):
        p_t = matvec(rz_t, [a - b for a, b in zip(truth[t][0], p0)])
        return math.dist(p, p_t)

    ned_to_enu = transpose(R_NED_ENU)
    live_err, batch_err = [], []
    for m in odometry:
        t = m.time_usec - offset_us
        if t in batch and t in truth:
            live_err.append(error(matvec(ned_to_enu, [m.x, m.y, m.z]), t))
            batch_err.append(error(batch[t][0], t))
    rms = lambda e: math.sqrt(sum(x * x for x in e) / max(len(e), 1))
    expect(len(live_err) > 200 and rms(live_err) <= rms(batch_err) + RMS_MARGIN_M,
           f"position RMS against the truth: live {rms(live_err):.3f} m, batch {rms(batch_err):.3f} m")
    print(f"position RMS against the truth (start frame, {len(live_err)} times): live {rms(live_err) * 100:.1f} cm, "
          f"rio run {rms(batch_err) * 100:.1f} cm")
    expect(worst_ratio <= 1.0, f"live and batch positions differ by up to {worst_ratio:.2f} times the bound")
    print(f"ODOMETRY {len(odometry)}, compared with rio run at {compared} times: worst position difference "
          f"{worst * 100:.2f} cm, {worst_ratio:.2f} of the bound {SIGMAS:g} sqrt(2 tr P); "
          f"TIMESYNC answered {autopilot.timesync_replies}, IMU stream requests {autopilot.interval_requests}")

    # Faults: a corrupt header byte in every 50th frame (a corrupt point value cannot be told:
    # the format has no checksum; RANSAC takes such a point for an outlier), an old frame
    # number, and the cable pulled in the middle of frame
    # 100: half of it, then nothing for about half a second.
    def faults(k, packet):
        if k % 50 == 7:  # the packet length's second byte: the frame no longer adds up
            return packet[:13] + bytes([packet[13] ^ 0x40]) + packet[14:]
        if k == 100:
            return packet[: len(packet) // 2]
        if 100 < k <= 107:
            return None
        if k == 150:  # an old frame number: out of order
            return packet[:20] + struct.pack("<I", 900) + packet[24:]
        return packet

    odometry, stdout, stderr, _ = session(args, work, "live-faults", faults)
    expect(len(odometry) > 200, f"with faults: only {len(odometry)} ODOMETRY messages")
    expect("warning" in stdout, "with faults: no warning in the summary")
    with open(os.path.join(work, "live-faults", "warnings.txt")) as f:
        warnings = f.read()
    for needle in ("dropped", "frames lost", "out of order", "cut short"):
        expect(needle in warnings, f"with faults: no '{needle}' warning in warnings.txt")
    print("with faults:", [l.strip() for l in stdout.splitlines() if "warning" in l][:3])
    refused = wrong_cfg_reply(args, work)
    expect(refused.returncode == 2 and "line 4" in refused.stderr and "Error -1" in refused.stderr,
           f"a refused .cfg line: exit {refused.returncode}, stderr {refused.stderr.strip()!r}")
    print("a refused .cfg line:", refused.stderr.strip())
    if failures:
        sys.exit("FAILED:\n  " + "\n  ".join(failures))
    print("ok")


def wrong_cfg_reply(args, work):
    """`rio live` with a radar CLI that refuses the .cfg's third command (its line 4)."""
    flight = os.path.join(work, "flight")
    cfg = os.path.join(work, "radar.cfg")
    with open(cfg, "w") as f:
        f.write("% test profile\nsensorStop\nflushCfg\nprofileCfg 0 60 7\nsensorStart\n")
    master, slave, cli_path = open_pty()
    data_master, data_slave, data_path = open_pty()

    def answer():
        heard = b""
        replies = iter(["Ignored: Sensor is already stopped", "Done", "Error -1", "Done"])
        while True:
            try:
                chunk = os.read(master, 256)
            except OSError:
                return
            if not chunk:
                return
            heard += chunk
            while b"\n" in heard:
                line, heard = heard.split(b"\n", 1)
                reply = next(replies, "Done")
                os.write(master, line + b"\r\n" + reply.encode() + b"\r\nmmwDemo:/>")

    threading.Thread(target=answer, daemon=True).start()
    r = subprocess.run([args.rio, "live", "--radar", data_path, "--radar-cli", cli_path, "--radar-cfg", cfg,
                        "--imu", f"udp:127.0.0.1:{free_udp_port()}", "--calibration",
                        os.path.join(flight, "calibration.toml"), "--out", os.path.join(work, "live-cfg")],
                       capture_output=True, text=True, timeout=30)
    for fd in (master, slave, data_master, data_slave):
        os.close(fd)
    return r


if __name__ == "__main__":
    main()
