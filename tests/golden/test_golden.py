"""Missions and reports are byte-identical to the recorded ones (tests/golden/hashes.json).

The hashes were recorded on main before the house was re-arranged (issue 9),
so a refactor that changes any mission byte or report field fails here.
"""

from __future__ import annotations

import json

import pytest

from .cases import CASES, HASHES, run_case

RECORDED = json.loads(HASHES.read_text())


@pytest.mark.parametrize("name", sorted(CASES))
def test_case_matches_recorded_bytes(name, tmp_path):
    assert run_case(name, tmp_path) == RECORDED[name]
