"""Inverse design: from a target fold line or curvature to the pieces that make it.

targets   -- the target line: arc length samples, curvature, torsion and points
isometric -- kappa_g_i(l) = kappa(l) cos(alpha_i) at a given fold angle, and the ruling-validity widths
equilibrium -- kappa_g_i(l) fitted so the pieces' free-hinge equilibrium traces a twisted target
lce       -- the strip width of an S+/S-/A+/A- LCE fold whose equilibrium curvature is a target
forward   -- the independent forward check: the ruled surface of the designed pieces and its seam

Physics only: numbers, arrays and callables in, typed results out (no recipe objects).
"""
