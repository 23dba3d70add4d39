"""Coverage: viewpoints generated from the structure and the camera, and the coverage of any stops.

Modules, in pipeline order: :mod:`.spec` (the scene section), :mod:`.surfaces`
(samples on the target faces), :mod:`.occlusion` (exact segment tests,
a BVH for meshes), :mod:`.visibility` (what a camera sees; what is
coverable), :mod:`.select` (candidates and the set multicover),
:mod:`.measure` (areas and fraction), :mod:`.generate` (the ``cov-<k>``
stops), :mod:`.stops` (the camera stops of a mission file).
"""

from __future__ import annotations

from .generate import Viewpoints, generate_viewpoints, with_viewpoints
from .measure import CoverageResult, measure, prepare
from .spec import CoverageSpec

__all__ = ["CoverageSpec", "CoverageResult", "Viewpoints", "generate_viewpoints", "with_viewpoints", "measure",
           "prepare"]
