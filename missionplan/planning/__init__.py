"""Planning: zones, roadmaps, shortest paths, tours, leg costs, and :func:`plan` (Algorithm 1 or flat)."""

from .planner import Plan as Plan
from .planner import plan as plan
