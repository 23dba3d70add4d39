"""HiGHS through highspy (missionplan/lp.py): silent from the first call, and the polytope LPs as scipy poses them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from missionplan.lp import OPTIMAL, UNBOUNDED, solve_dense

ROOT = Path(__file__).resolve().parents[1]

# One small LP on a fresh instance of the given class, in a fresh interpreter: what it prints is HiGHS's.
_PROBE = r"""
import sys
import numpy as np
import highspy
from missionplan.lp import Highs, solve_dense
h = Highs() if sys.argv[1] == "ours" else highspy.Highs()
h.addRows(1, np.array([1.0]), np.array([np.inf]), 0, np.zeros(1, np.int32), np.zeros(0, np.int32), np.zeros(0))
h.addCols(2, np.ones(2), np.zeros(2), np.ones(2), 2, np.array([0, 1], np.int32), np.zeros(2, np.int32), np.ones(2))
h.run()
solve_dense(np.array([-1.0]), np.array([[1.0]]), np.array([2.0]), np.array([0.0]), np.array([np.inf]))
"""


def _printed(kind: str) -> str:
    out = subprocess.run([sys.executable, "-c", _PROBE, kind], capture_output=True, text=True, check=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    return out.stdout + out.stderr


def test_highs_prints_nothing():
    assert _printed("ours") == ""


def test_the_probe_sees_what_a_default_instance_prints():
    """The control: highspy's own class prints HiGHS's banner and log, so the probe above can fail."""
    assert "HiGHS" in _printed("highspy")


def _halfspaces(rng, kind):
    if kind == "box":  # the Chebyshev centre of a box that is no cube is not unique: the solver picks one
        lo = rng.uniform(-10, 10, 3)
        return np.r_[np.eye(3), -np.eye(3)], np.r_[lo + rng.uniform(0.5, 20, 3), -lo]
    A = rng.normal(size=(int(rng.integers(4, 30)), 3))
    return A / np.linalg.norm(A, axis=1)[:, None], rng.uniform(0.5, 5, len(A))


@pytest.mark.parametrize("kind", ["box", "random"])
def test_the_chebyshev_centre_is_scipys_to_the_bit(kind):
    """The LP of polytope.from_halfspaces: the same status and the same centre as scipy's linprog."""
    rng = np.random.default_rng(7)
    c = np.array([0.0, 0.0, 0.0, -1.0])
    unbounded = 0
    for _ in range(60):
        A, b = _halfspaces(rng, kind)
        A_ub = np.c_[A, np.ones(len(A))]
        ref = linprog(c, A_ub=A_ub, b_ub=b, bounds=[(None, None)] * 3 + [(0, None)])
        status, x = solve_dense(c, A_ub, b, [-np.inf] * 3 + [0.0], [np.inf] * 4)
        assert (status == OPTIMAL) == (ref.status == 0) and (status == UNBOUNDED) == (ref.status == 3)
        if ref.status == 0:
            assert np.array_equal(x, ref.x)
        unbounded += ref.status == 3
    assert kind == "box" or unbounded > 0  # random halfspaces are often open: both outcomes were seen
