"""Shared pieces of the MAVLink tests: a small mission, race-free ports, a vehicle process, a lossy proxy."""

from __future__ import annotations

import json
import os
import random
import select
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HOME = (45.4785, 9.2272, 122.0)


def small_mission():
    """Take-off, four waypoints (two stops with a 1 s hold), landing; about 40 m at 5 m/s."""
    from missionplan.mission import Mission
    from missionplan.scene import Origin

    pos = np.array([[0.0, 8.0, 4.0], [6.0, 8.0, 5.0], [6.0, 0.0, 5.0], [0.0, 0.0, 4.0]])
    return Mission(
        name="small", origin=Origin(*HOME), start=np.zeros(3), takeoff_height=4.0, speed=5.0,
        positions=pos, yaw=np.array([0.0, 90.0, 180.0, 270.0]), stop=np.array([False, True, True, False]),
        hold=np.array([0.0, 1.0, 1.0, 0.0]), acceptance=np.array([0.5, 0.2, 0.2, 0.5]),
        point=np.array([-1, 0, 1, -1]), point_names=("", "a", "b", ""))


def write_small_plan(folder: Path, name: str = "small.plan") -> Path:
    from missionplan.export.qgc_plan import write_qgc_plan

    path = Path(folder) / name
    write_qgc_plan(small_mission(), path)
    return path


def quiet_port():
    """A bound UDP socket that never answers, and its port: "nobody there" for a client sending to it.

    The test holds the socket for as long as it uses the port, so no other
    process can take the port meanwhile. Close it when done.
    """
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    return s, s.getsockname()[1]


def listening_gcs(sysid=240, compid=190):
    """A pymavlink ground station bound to a port the system picked (``udpin:127.0.0.1:0``), and that port.

    Bind it before starting the vehicle that sends to the port: the socket is
    held from the start, so there is no bind-then-release race.
    """
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=sysid, source_component=compid,
                                      dialect="common")
    return conn, conn.port.getsockname()[1]


def real_sitl_available() -> bool:
    try:
        import sitl  # noqa: F401
        return hasattr(sitl, "Flight")
    except Exception:
        return False


def cli(*args, timeout=60, **kw) -> subprocess.CompletedProcess:
    """Run ``missionplan ARGS`` in a subprocess (bounded)."""
    return subprocess.run([sys.executable, "-c", "from missionplan.cli import main; main()", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT, **kw)


class VehicleProcess:
    """``missionplan sitl`` as a subprocess, as a user starts it."""

    def __init__(self, *args, exit_after_landing=True):
        cmd = [sys.executable, "-c", "from missionplan.cli import main; main()", "sitl", *map(str, args)]
        if exit_after_landing:
            cmd.append("--exit-after-landing")
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                                     env={**os.environ, "PYTHONPATH": str(ROOT)})
        self._early_stderr: list[str] = []

    def listening(self, count=1) -> list[str]:
        """The ``udpout://`` URLs to reach its ``--out udpin://HOST:0`` links, from its ``sitl: listening on URL`` lines.

        Reads stderr line by line (blocking; the test's timeout bounds it)
        until ``count`` such lines or the end of the process's output.
        """
        urls = []
        while len(urls) < count:
            line = self.proc.stderr.readline()
            if not line:
                break
            self._early_stderr.append(line)
            if line.startswith("sitl: listening on udpin://"):
                urls.append("udpout://" + line.strip().removeprefix("sitl: listening on udpin://"))
        assert len(urls) == count, f"missionplan sitl reported {urls}; stderr so far: {''.join(self._early_stderr)}"
        return urls

    def result(self, timeout=60) -> dict:
        out, err = self.proc.communicate(timeout=timeout)
        self.stderr = "".join(self._early_stderr) + err
        assert self.proc.returncode == 0, err
        return json.loads(out.strip().splitlines()[-1])

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.communicate(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.communicate()


def start_vehicle_thread(**kw):
    """An in-process vehicle (stand-in simulator unless ``sim`` is given); returns (vehicle, stop_event)."""
    from missionplan.mavlink.vehicle import MavlinkVehicle
    from tests.mavlink import kinematic

    kw.setdefault("home", HOME)
    kw.setdefault("sim", kinematic)
    vehicle = MavlinkVehicle(**kw)
    stop = threading.Event()
    th = threading.Thread(target=vehicle.run, kwargs={"should_stop": stop.is_set}, daemon=True)
    th.start()
    vehicle._thread = th
    return vehicle, stop


def listening_vehicle(**kw):
    """An in-process vehicle listening on a port it bound itself (``udpin://127.0.0.1:0``): no port race.

    Returns (vehicle, stop_event, url): the client connects with ``url``
    (``udpout://127.0.0.1:PORT``); the vehicle answers whoever talks to it.
    """
    v, stop = start_vehicle_thread(outs=["udpin://127.0.0.1:0"], **kw)
    return v, stop, f"udpout://127.0.0.1:{v.links[0].port}"


class LossyProxy:
    """A UDP relay between a vehicle and a client that drops and duplicates datagrams (seeded).

    Both sides are sockets bound to ports the system picked and held from the
    start (no port race): the vehicle sends to ``vehicle_port``, the client
    sends to ``client_port`` (``udpout://``); each side's peer is whoever last
    sent to it, and datagrams wait for the other side's peer to be known.
    """

    def __init__(self, *, drop=0.10, dup=0.05, seed=1):
        self.rng = random.Random(seed)
        self.drop, self.dup = drop, dup
        self.a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.a.bind(("127.0.0.1", 0))
        self.b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.b.bind(("127.0.0.1", 0))
        self.vehicle_port, self.client_port = self.a.getsockname()[1], self.b.getsockname()[1]
        self.vehicle_addr = self.client_addr = None
        self.dropped = self.duplicated = self.relayed = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _relay(self, sock, data, addr):
        if self.rng.random() < self.drop:
            self.dropped += 1
            return
        copies = 2 if self.rng.random() < self.dup else 1
        self.duplicated += copies - 1
        for _ in range(copies):
            try:
                sock.sendto(data, addr)
                self.relayed += 1
            except OSError:
                pass

    def _run(self):
        while not self._stop.is_set():
            ready, _, _ = select.select([self.a, self.b], [], [], 0.05)
            for s in ready:
                try:
                    data, addr = s.recvfrom(65535)
                except OSError:
                    continue
                if s is self.a:
                    self.vehicle_addr = addr
                    if self.client_addr is not None:
                        self._relay(self.b, data, self.client_addr)
                else:
                    self.client_addr = addr
                    if self.vehicle_addr is not None:
                        self._relay(self.a, data, self.vehicle_addr)

    def close(self):
        self._stop.set()
        self._thread.join(2)
        self.a.close()
        self.b.close()


def wait_until(pred, timeout, step=0.05):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step)
    return pred()
