"""The command line runs OpenBLAS on one thread unless the user chose otherwise (set before numpy loads)."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_PROBE = "import missionplan.cli, os, sys; print(os.environ.get('OPENBLAS_NUM_THREADS'), 'numpy' in sys.modules)"


def _probe(env):
    out = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, check=True, cwd=ROOT,
                         env={**env, "PYTHONPATH": str(ROOT)})
    return out.stdout.split()


def test_one_blas_thread_by_default_set_before_numpy():
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    assert _probe(env) == ["1", "False"]


def test_the_users_choice_stands():
    assert _probe({**os.environ, "OPENBLAS_NUM_THREADS": "3"})[0] == "3"
