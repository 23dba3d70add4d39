"""A process pool under Ctrl-C: no worker outlives the interrupt, wherever in the pool's life it lands.

CI once hung 60 s after ``missionplan build`` printed ``interrupted``: an
interrupt while the pool started or stopped left workers running, and they
held the command's stdout and stderr open. Here the interrupt is a real
SIGINT sent at random moments (a timer), with and without the command
line's handler, and the leftover processes are counted by the OS's own
account (multiprocessing.active_children reaps and lists what is alive).
"""

from __future__ import annotations

import multiprocessing
import os
import random
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from missionplan import _interrupt
from missionplan.planning import parallel

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(autouse=True)
def _own_state(monkeypatch):
    """Each test records into its own state and its own unraisable hook; this process's stay as they were."""
    monkeypatch.setattr(_interrupt, "_state", {"received": False, "reported": False})
    monkeypatch.setattr(sys, "unraisablehook", sys.unraisablehook)


def _nap(scene, x):
    time.sleep(0.02)
    return x


def _interrupted_runs(count: int, seed: int) -> list[float]:
    """Run a two-worker pool ``count`` times, each SIGINTed at a random moment: the moments that left workers alive."""
    rng = random.Random(seed)
    old = signal.signal(signal.SIGALRM, lambda *a: os.kill(os.getpid(), signal.SIGINT))
    bad = []
    try:
        for _ in range(count):
            delay = rng.uniform(0.0005, 0.06)
            signal.setitimer(signal.ITIMER_REAL, delay)
            try:
                out = parallel._process_map(2, _nap, None, [(i,) for i in range(8)], lambda d, t: None)
                assert out == list(range(8))
            except KeyboardInterrupt:
                pass
            signal.setitimer(signal.ITIMER_REAL, 0)
            left = multiprocessing.active_children()
            if left:
                bad.append(delay)
                for p in left:
                    p.kill()
                    p.join()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return bad


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX timers and signals")
# With Python's own handler a random interrupt may land in one of multiprocessing's finalizers, which Python
# can only report as "ignored" (pytest turns that into a warning): expected here, and not what is tested.
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_no_worker_outlives_an_interrupt_library_handler():
    """Python's own SIGINT handler (the library used in-process): before the fix 29 of 300 left workers."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)  # importing the CLI (other tests) installs its own
    try:
        assert _interrupted_runs(80, 1) == []
    finally:
        signal.signal(signal.SIGINT, old)


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX timers and signals")
def test_no_worker_outlives_an_interrupt_cli_handler(monkeypatch):
    """The command line's handler (records the interrupt): the same, and received() says it came."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    _interrupt.install()
    try:
        assert _interrupted_runs(80, 2) == []
        assert _interrupt.received()
    finally:
        signal.signal(signal.SIGINT, old)


@pytest.fixture
def python_handler():
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_deferred_holds_the_interrupt_until_the_block_ends(python_handler):
    steps = []
    with pytest.raises(KeyboardInterrupt):
        with _interrupt.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)  # the handler has run by now: it only held the interrupt back
            steps.append("still inside")
            with _interrupt.deferred():  # nested: the outer block raises
                steps.append("nested")
        steps.append("never")
    assert steps == ["still inside", "nested"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with _interrupt.deferred():  # nothing pending: nothing raised
        steps.append("quiet")
    assert steps[-1] == "quiet"


def test_an_exception_leaving_a_deferred_block_wins(python_handler):
    with pytest.raises(ValueError):
        with _interrupt.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
            raise ValueError("first")
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_workers_die_with_a_killed_parent(tmp_path):
    """SIGKILL the parent mid-map (no cleanup can run): its workers are gone within seconds, not orphaned."""
    script = textwrap.dedent("""
        import os, sys, time, multiprocessing
        from missionplan.planning import parallel
        def slow(scene, x):
            time.sleep(60)
        if __name__ == "__main__":
            import threading
            def report():
                while not multiprocessing.active_children():
                    time.sleep(0.01)
                time.sleep(0.3)
                print(" ".join(str(p.pid) for p in multiprocessing.active_children()), flush=True)
            threading.Thread(target=report, daemon=True).start()
            parallel._process_map(2, slow, None, [(1,), (2,)], lambda d, t: None)
    """)
    path = tmp_path / "orphans.py"
    path.write_text(script)
    proc = subprocess.Popen([sys.executable, str(path)], stdout=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=ROOT))
    pids = [int(p) for p in proc.stdout.readline().split()]
    assert len(pids) == 2
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 10
    alive = pids
    while alive and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = [p for p in pids if _alive(p)]
    assert alive == [], "workers outlived their killed parent"


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"  # a zombie is dead, waiting for init to reap it
    except FileNotFoundError:
        return False


def test_an_interrupt_python_can_only_ignore_is_silent_and_recorded():
    """A SIGINT landing in a __del__ is "ignored" by Python with a traceback; under the CLI's handler it is quiet and recorded."""
    code = textwrap.dedent("""
        import gc, os, signal, sys
        from missionplan import _interrupt
        _interrupt.install()
        class Slow:
            def __del__(self):
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(10**6):
                    pass
        Slow()
        gc.collect()
        print("received", _interrupt.received())
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, PYTHONPATH=ROOT))
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "received True"
    assert done.stderr == ""


def test_someone_elses_interrupt_in_a_del_is_not_recorded():
    """With Python's own handler in place, a KeyboardInterrupt Python ignores is not ours: not recorded, hook as usual."""
    seen = []
    hook = _interrupt._unraisable(seen.append)

    class Unraisable:
        exc_value = KeyboardInterrupt()

    hook(Unraisable())
    assert not _interrupt.received() and len(seen) == 1
    _interrupt._state["received"] = True  # our handler ran: the same is quiet
    hook(Unraisable())
    assert len(seen) == 1
    _interrupt._state["received"] = False


def test_a_second_interrupt_is_not_held(python_handler):
    """Ctrl-C twice inside a deferred block (a stop that hangs): the second is raised at once."""
    steps = []
    with pytest.raises(KeyboardInterrupt):
        with _interrupt.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
            steps.append("held")
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
            steps.append("never")
    assert steps == ["held"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
