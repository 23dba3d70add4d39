"""Verification independent of the planner: ``missionplan check`` and the fcl leg checks."""
