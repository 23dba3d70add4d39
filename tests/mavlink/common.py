"""Shared pieces of the MAVLink tests: a small mission, free ports, a vehicle process, a lossy proxy."""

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


def free_port() -> int:
    """A port that was free a moment ago (bind, read, release): another process may take it before it is used.

    Prefer `listening_vehicle`, which has the vehicle bind port 0 itself and
    report the port it got; this remains for the subprocess and proxy tests.
    """
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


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

    def result(self, timeout=60) -> dict:
        out, err = self.proc.communicate(timeout=timeout)
        self.stderr = err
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

    The vehicle sends to ``vehicle_port``; the proxy relays to the client listening on
    ``client_port`` and relays the client's answers back to the vehicle.
    """

    def __init__(self, vehicle_port: int, client_port: int, *, drop=0.10, dup=0.05, seed=1):
        self.rng = random.Random(seed)
        self.drop, self.dup = drop, dup
        self.a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.a.bind(("127.0.0.1", vehicle_port))
        self.b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.b.bind(("127.0.0.1", 0))
        self.client = ("127.0.0.1", client_port)
        self.vehicle_addr = None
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
                    self._relay(self.b, data, self.client)
                elif self.vehicle_addr is not None:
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
