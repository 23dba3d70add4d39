"""Geometry: convex polytopes and exact clearance, nearest surfaces and headings, fcl shapes, geodesy."""
