"""HiGHS, the linear-programming solver of the tour bound and of the polytope checks, through ``highspy``.

``highspy`` is HiGHS's own Python package. scipy bundles HiGHS as well, but
behind a private binding (``scipy.optimize._highspy``), and importing
``scipy.optimize`` costs about 0.3 s at start-up against about 0.01 s for
``highspy``.

HiGHS prints nothing here: :class:`Highs` switches its log off before the
first call that could print (its banner goes to the process's standard
output, below Python, so ``--json`` output would carry it).
"""

from __future__ import annotations

import highspy
import numpy as np

__all__ = ["Highs", "OPTIMAL", "UNBOUNDED", "solve_dense"]

#: HiGHS's model status of a solved LP ...
OPTIMAL = highspy.HighsModelStatus.kOptimal
#: ... and of one whose objective is unbounded.
UNBOUNDED = highspy.HighsModelStatus.kUnbounded


class Highs(highspy.Highs):
    """A HiGHS instance whose log is off from the start.

    highspy's constructor installs its callback handler with
    :meth:`enableCallbacks`, and HiGHS prints its banner on that first call
    while ``output_flag`` still has its default (on); switching the option
    off just before keeps every instance silent.
    """

    def enableCallbacks(self):
        self.silent()
        super().enableCallbacks()


def solve_dense(c, A_ub, b_ub, lower, upper):
    """``min c x`` s.t. ``A_ub x <= b_ub``, ``lower <= x <= upper``: (HiGHS's model status, ``x``).

    As scipy's ``linprog(method="highs")`` poses it: the column-wise matrix
    without its zero entries, presolve on, dual simplex.
    """
    A = np.asarray(A_ub, float)
    m, n = A.shape
    nz = A.T != 0  # column by column
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, m
    lp.col_cost_ = np.asarray(c, float)
    lp.col_lower_, lp.col_upper_ = np.asarray(lower, float), np.asarray(upper, float)
    lp.row_lower_, lp.row_upper_ = np.full(m, -np.inf), np.asarray(b_ub, float)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = n, m
    lp.a_matrix_.start_ = np.r_[0, np.cumsum(nz.sum(axis=1))].astype(np.int32)
    lp.a_matrix_.index_ = np.nonzero(nz)[1].astype(np.int32)
    lp.a_matrix_.value_ = A.T[nz]
    h = Highs()
    h.setOptionValue("presolve", "on")
    h.setOptionValue("simplex_strategy", 1)  # dual simplex
    h.passModel(lp)
    h.run()
    return h.getModelStatus(), np.asarray(h.getSolution().col_value)
