"""Zones in parallel: the same mission bytes in-process, in local processes and on a Dask cluster;
large-scene mode (sparse searches) stays clear and complete; memory is checked before allocating;
Ctrl-C stops a build cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from missionplan import examples
from missionplan.errors import CoverageError, MemoryLimitError, SafetyError, SceneError, UnreachableError
from missionplan.export import write_qgc_plan
from missionplan.mission import from_plan
from missionplan.planning import nearpaths
from missionplan.planning.planner import plan
from missionplan.scene import parse_scene
from missionplan.verify.legs import assert_mission_clear, assert_visits_once

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _grid(columns=3, rows=2, points=6, samples=150):
    raw = examples.pylon_grid(columns, rows, points_per_pylon=points)
    raw["planner"].update(intermediate_points=samples, global_intermediate_points=300)
    return raw


def _plan_bytes(p, path) -> bytes:
    write_qgc_plan(from_plan(p), path)
    return path.read_bytes()


def test_workers_and_dask_give_the_same_bytes(tmp_path):
    distributed = pytest.importorskip("distributed")
    scene = parse_scene(_grid())
    one = _plan_bytes(plan(scene, workers=1), tmp_path / "one.plan")
    two = _plan_bytes(plan(scene, workers=2), tmp_path / "two.plan")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        seen = []
        p = plan(scene, scheduler=cluster.scheduler_address, progress=lambda *a: seen.append(a))
        dask = _plan_bytes(p, tmp_path / "dask.plan")
    assert one == two == dask
    assert seen[-1] == ("zones", 6, 6)  # every zone reported


def test_large_scene_mode_is_complete_and_clear(monkeypatch):
    """Sparse searches (windows of 12, searches cut at one edge radius) on a small grid, checked with fcl."""
    import missionplan.planning.hierarchy as hierarchy

    monkeypatch.setattr(hierarchy, "REFINE_WINDOW", 12)
    monkeypatch.setattr(hierarchy, "NEAR_RADII", 1.0)
    scene = parse_scene(_grid())
    p = plan(scene)
    assert isinstance(p.legs.closure, nearpaths.NearClosure)
    n_terms = len(scene.points) + 1
    assert p.legs.closure.near.nnz < n_terms * n_terms  # not every pair was searched
    mission = from_plan(p)
    assert_visits_once(mission, scene)
    assert_mission_clear(mission, scene)
    assert p.length >= p.lower_bound - 1e-6


@pytest.mark.parametrize("refine", [True, False])
def test_sparse_mode_gives_the_same_bytes_forked(monkeypatch, tmp_path, refine):
    """Sparse searches with the stages forked: without refine the global searches wait for the zones' units."""
    import missionplan.planning.hierarchy as hierarchy

    monkeypatch.setattr(hierarchy, "REFINE_WINDOW", 12)
    raw = _grid()
    raw["planner"]["refine"] = refine
    scene = parse_scene(raw)
    one = _plan_bytes(plan(scene, workers=1), tmp_path / "one.plan")
    p = plan(scene, workers=2)
    assert p.timings.get("processes") == 3 and isinstance(p.legs.closure, nearpaths.NearClosure)
    assert _plan_bytes(p, tmp_path / "two.plan") == one


def test_stand_in_lengths_never_exceed_the_roadmap(monkeypatch):
    """Beyond the limit a pair's stand-in is at most its true roadmap length (an independent full Dijkstra)."""
    from scipy.sparse.csgraph import dijkstra

    from missionplan.planning.roadmap import build_roadmap

    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 30, (60, 3))
    scene = parse_scene(_grid(2, 1, 3))
    rm = build_roadmap("t", pts[:10], pts[10:], 9.0, scene.obstacle_set, 0.0)
    near = nearpaths.near_closure(rm.graph, np.arange(10), pts[:10], 12.0)
    full = dijkstra(rm.graph, directed=False, indices=np.arange(10))[:, :10]
    got = near.block(np.arange(10))
    known = full <= 12.0
    assert np.allclose(got[known], full[known])
    assert np.all(got[~known] <= full[~known] + 1e-9)
    a, b = np.nonzero(np.isfinite(full) & ~known)
    for (x, y), c in zip(zip(a, b), near.chains(list(zip(a.tolist(), b.tolist())))):
        assert c[0] == x and c[-1] == y
        assert np.isclose(np.linalg.norm(np.diff(pts[c], axis=0), axis=1).sum(), full[x, y])


@pytest.mark.parametrize("limit", [4.0, 9.0, 25.0])
def test_local_searches_give_the_same_lengths_bit_for_bit(limit, monkeypatch):
    """near_closure on the nodes within the limit of each chunk's sources equals the search over the whole roadmap,
    exactly (entries and values), and an independent full Dijkstra where it is within the limit."""
    from scipy.sparse.csgraph import dijkstra

    from missionplan.planning.roadmap import build_roadmap

    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 40, (900, 3))
    scene = parse_scene(_grid(2, 1, 3))
    rm = build_roadmap("t", pts[:120], pts[120:], 6.0, scene.obstacle_set, 0.0)
    monkeypatch.setattr(nearpaths, "CHUNK_BYTES", 8 * len(pts) * 16)  # chunks of 16 sources
    whole = nearpaths.near_closure(rm.graph, np.arange(120), pts[:120], limit).near
    local = nearpaths.near_closure(rm.graph, np.arange(120), pts[:120], limit, nodes=rm.nodes).near
    assert whole.nnz > 0 and (whole != local).nnz == 0
    assert np.array_equal(whole.toarray(), local.toarray())
    full = dijkstra(rm.graph, directed=False, indices=np.arange(120))[:, :120]
    got = local.toarray()
    inside = (full <= limit) & ~np.eye(120, dtype=bool)
    assert np.allclose(got[inside] - 1.0, full[inside], rtol=0, atol=1e-9)


def test_memory_estimate_fails_before_allocating(monkeypatch):
    import missionplan.planning.hierarchy as hierarchy

    monkeypatch.setattr(hierarchy, "REFINE_WINDOW", 12)
    monkeypatch.setattr(nearpaths, "available_memory", lambda: 1e6)
    with pytest.raises(MemoryLimitError, match="planner.global_edge_radius"):
        plan(parse_scene(_grid()))


def _interrupt_build(folder, scene, delay: float) -> tuple[int | None, str]:
    """Start ``missionplan build`` in ``folder``, SIGINT it after ``delay`` s: (status, stderr); None if it ended first."""
    out = folder / "big.plan"
    env = dict(os.environ, PYTHONPATH=ROOT)
    proc = subprocess.Popen([sys.executable, "-m", "missionplan", "build", str(scene), "-o", str(out), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=folder)
    time.sleep(delay)
    if proc.poll() is not None:
        proc.communicate()
        return None, ""
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    return proc.returncode, err


@pytest.fixture(scope="module")
def grid_scene(tmp_path_factory):
    scene = tmp_path_factory.mktemp("grid") / "big.yaml"
    scene.write_text(yaml.safe_dump(examples.pylon_grid(8, 6)))
    return scene


def test_ctrl_c_stops_cleanly(tmp_path, grid_scene):
    """SIGINT during planning: exit 130, the one line, nothing written (not even a temporary)."""
    code, err = _interrupt_build(tmp_path, grid_scene, 4.0)
    assert code is not None, "the build ended before it could be interrupted"
    assert code == 130 and err.strip() == "interrupted", (code, err[-1500:])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("delay", [0.4, 0.7, 1.0, 1.5])
def test_ctrl_c_while_starting_up(tmp_path, grid_scene, delay):
    """SIGINT while the command line imports (numpy, scipy, the planner, numba): the same one line and 130.

    Before, about one such interrupt in six killed ``python -m missionplan``
    by SIGINT itself (status -2, nothing printed: CPython's exec() flag, see
    missionplan/_interrupt.py), or exited 130 silently, or 1 with numba's
    ImportError. (The interpreter's own first ~0.06 s, before any missionplan
    code runs, stay Python's: not tested.)
    """
    code, err = _interrupt_build(tmp_path, grid_scene, delay)
    if code is None:
        pytest.skip(f"the build ended within {delay} s")
    assert code == 130 and err.strip() == "interrupted", (code, err[-1500:])
    assert list(tmp_path.iterdir()) == []


def test_roadmap_memory_estimate_names_the_knob(monkeypatch):
    from missionplan.planning import stages

    monkeypatch.setattr(stages, "CHECK_FROM", 0)
    monkeypatch.setattr(nearpaths, "available_memory", lambda: 1e6)
    with pytest.raises(MemoryLimitError, match="planner.intermediate_points") as info:
        plan(parse_scene(_grid()))
    assert info.value.exit_code == 1 and info.value.estimate > 1e6


def test_cli_memory_error_is_one_line_exit_1(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from missionplan.cli import app
    from missionplan.planning import stages

    monkeypatch.setattr(stages, "CHECK_FROM", 0)
    monkeypatch.setattr(nearpaths, "available_memory", lambda: 1e6)
    scene = tmp_path / "g.yaml"
    scene.write_text(yaml.safe_dump(_grid()))
    out = tmp_path / "g.plan"
    r = CliRunner().invoke(app, ["build", str(scene), "-o", str(out), "--workers", "1"])
    assert r.exit_code == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "GB" in lines[0] and "lower planner." in lines[0], r.stderr
    assert not out.exists()


def test_flat_plan_checks_its_all_pairs_memory(monkeypatch, tmp_path):
    """--flat holds paths between all terminals: too big for the machine is exit 1 naming the way out, nothing written."""
    from typer.testing import CliRunner

    from missionplan.cli import app

    raw = _grid()
    T = 1 + len(parse_scene(raw).points)
    need = 3500.0 * T * (T - 1) / 2  # the legs alone, without the Dijkstra rows
    monkeypatch.setattr(nearpaths, "available_memory", lambda: need * 0.9)
    with pytest.raises(MemoryLimitError, match="plan hierarchically"):
        plan(parse_scene(raw), method="flat")
    scene = tmp_path / "g.yaml"
    scene.write_text(yaml.safe_dump(raw))
    out = tmp_path / "g.plan"
    r = CliRunner().invoke(app, ["build", str(scene), "-o", str(out), "--flat"])
    assert r.exit_code == 1, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "flat plan" in lines[0] and "without --flat" in lines[0], r.stderr
    assert not out.exists()
    monkeypatch.setattr(nearpaths, "available_memory", lambda: 64 * 2**30)  # enough: the same scene plans
    assert plan(parse_scene(raw), method="flat").length > 0


def _unreachable_zone(scene, k):
    raise UnreachableError([f"p{k}"], "planner.intermediate_points", "zone")


@pytest.mark.timeout(60)
def test_a_zone_error_in_a_worker_reaches_the_caller():
    """A typed error raised in a worker process is raised in the caller, with its fields (before: the pool hung)."""
    from missionplan.planning.parallel import zone_runner

    with pytest.raises(UnreachableError, match="unreachable: p") as info:
        zone_runner(2)(_unreachable_zone, None, [(1,), (2,)])
    assert info.value.knob == "planner.intermediate_points" and info.value.exit_code == 1


@pytest.mark.parametrize("error", [
    UnreachableError(["a", "b"], "planner.x", "detail"),
    MemoryLimitError("the step", 3e9, 1e9, "planner.y"),
    SceneError("obstacles[2].box", "must be below max", [1, 2]),
    CoverageError("goal not reached", ["pylon:north"]),
    SafetyError("too near"),
], ids=lambda e: type(e).__name__)
def test_errors_pickle_with_their_fields(error):
    import pickle

    back = pickle.loads(pickle.dumps(error))
    assert type(back) is type(error) and str(back) == str(error) and vars(back) == vars(error)


def test_small_scenes_overlap_their_stages_in_forked_processes():
    from missionplan.planning.parallel import PARALLEL_FROM, background

    assert background(2, None, 36).forked  # zones and bound beside the global roadmap
    assert not background(1, None, 36).forked  # in-process, in turn
    assert not background(2, None, PARALLEL_FROM).forked  # large: the zones' worker pool instead
    assert not background(2, "tcp://nowhere:8786", 36).forked


def test_the_report_says_when_phases_ran_side_by_side():
    from missionplan.report import plan_report

    scene = parse_scene(_grid(2, 1, 3, samples=80))
    forked, serial = plan(scene, workers=2), plan(scene, workers=1)
    assert forked.timings["processes"] == 3 and "processes" not in serial.timings
    mission = from_plan(forked)
    assert "(3 processes side by side)" in plan_report(forked, mission, 0, []).summary()
    assert "side by side" not in plan_report(serial, from_plan(serial), 0, []).summary()


def _dies(code):
    os._exit(code)


@pytest.mark.timeout(60)
def test_a_forked_job_raises_its_error_or_says_it_died():
    from missionplan.errors import MissionPlanError
    from missionplan.planning.parallel import Background

    with Background(True) as beside:
        job = beside.submit(_unreachable_zone, None, 7)
        with pytest.raises(UnreachableError, match="p7"):
            job.result()
        with pytest.raises(MissionPlanError, match="exit status 3"):
            beside.submit(_dies, 3).result()
        assert beside.submit(divmod, 17, 5).result() == (3, 2)


@pytest.fixture(scope="module")
def slow_bridge(tmp_path_factory):
    """The bridge with denser roadmaps: a small scene (forked stages) that plans for a few seconds."""
    raw = yaml.safe_load(open(os.path.join(ROOT, "missions", "bridge.yaml")))
    raw["planner"].update(intermediate_points=4000, global_intermediate_points=6000)
    scene = tmp_path_factory.mktemp("slow") / "bridge.yaml"
    scene.write_text(yaml.safe_dump(raw))
    return scene


@pytest.mark.parametrize("delay", [1.5, 2.5])
def test_ctrl_c_while_small_scene_stages_run_forked(tmp_path, slow_bridge, delay):
    """SIGINT while the zones and the bound run in forked processes: 130, one line, nothing written, none left over."""
    code, err = _interrupt_build(tmp_path, slow_bridge, delay)
    assert code is not None, "the build ended before it could be interrupted"
    assert code == 130 and err.strip() == "interrupted", (code, err[-1500:])
    assert list(tmp_path.iterdir()) == []


class _HeldAtFork:
    """A stream whose lock a thread of the parent holds at every fork while ``active``: in the child it stays held."""

    encoding = "utf-8"

    def __init__(self):
        import threading

        self.lock = threading.Lock()
        self.active = True
        self.held = False
        os.register_at_fork(before=self._before, after_in_parent=self._after)  # cannot be undone: inactive after

    def _before(self):
        if self.active:
            self.held = self.lock.acquire()

    def _after(self):
        if self.held:
            self.held = False
            self.lock.release()

    def write(self, text):
        with self.lock:
            return len(text)

    def flush(self):
        with self.lock:
            pass


def _prints_a_warning():
    print("warning: from a forked job", file=sys.stderr)
    return 1


@pytest.mark.timeout(60)
def test_a_forked_job_writes_through_its_own_streams(monkeypatch):
    """A progress display's thread may hold stderr's lock at the fork: the job must not write through that object."""
    from missionplan.planning.parallel import Background

    stream = _HeldAtFork()
    monkeypatch.setattr(sys, "stderr", stream)
    try:
        with Background(True) as beside:
            assert beside.submit(_prints_a_warning).result() == 1
    finally:
        stream.active = False


def test_a_job_runs_in_the_caller_when_no_process_can_be_forked(monkeypatch):
    """fork() failing (EAGAIN: a process limit; ENOMEM) is not the plan's failure: the job runs here instead."""
    import errno

    from missionplan.planning.parallel import Background

    def no_fork():
        raise OSError(errno.EAGAIN, "Resource temporarily unavailable")

    monkeypatch.setattr(os, "fork", no_fork)
    with Background(True) as beside:
        job = beside.submit(divmod, 17, 5)
        assert job.process is None and job.result() == (3, 2)
        with pytest.raises(UnreachableError, match="p4"):
            beside.submit(_unreachable_zone, None, 4).result()


class _NotRebuildable(Exception):
    """A third-party error that pickles but cannot be rebuilt: its __new__ and __init__ need two arguments.

    ``__new__`` too: once distributed is imported, tblib's exception pickling rebuilds errors without
    calling ``__init__`` (an error with only a two-argument ``__init__`` then comes back).
    """

    def __new__(cls, a, b):
        return super().__new__(cls, f"{a}/{b}")

    def __init__(self, a, b):
        super().__init__(f"{a}/{b}")


def _raises_not_rebuildable():
    raise _NotRebuildable("left", "right")


@pytest.mark.timeout(60)
def test_a_forked_error_that_cannot_be_rebuilt_arrives_as_its_text():
    from missionplan.errors import MissionPlanError
    from missionplan.planning.parallel import Background

    with Background(True) as beside:
        with pytest.raises(MissionPlanError, match="_NotRebuildable: left/right"):
            beside.submit(_raises_not_rebuildable).result()


def _not_rebuildable_zone(scene, k):
    raise _NotRebuildable("zone", k)


@pytest.mark.timeout(60)
def test_a_pool_worker_error_that_cannot_be_rebuilt_arrives_as_its_text():
    """In the zone pool such an error killed the result thread and the map waited for ever."""
    from missionplan.errors import MissionPlanError
    from missionplan.planning.parallel import zone_runner

    with pytest.raises(MissionPlanError, match="_NotRebuildable: zone/"):
        zone_runner(2)(_not_rebuildable_zone, None, [(1,), (2,)])
