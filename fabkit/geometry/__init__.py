"""Geometry core: kinematics, plane and space curves, isometric ruled surfaces."""
