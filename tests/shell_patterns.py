"""Reference director patterns for the shell tests and benchmark (built here until the director
stage lands): +1 discs, the four homogeneous ICF strips and a cross-shaped gripper.

Arc pattern on 0 < y < w: psi_c(y) = 1/2 arccos(2y/w - 1) (director along y at y = 0, along x at
y = w). Its edges actuate to circular arcs; with the paper's sign convention
  kg(psi=pi/2 edge, outer) = (lp^2 - la^2) / (2 w la lp^2),
  kg(psi=0 edge, inner)   = (la^2 - lp^2) / (2 w la^2 lp),
and the actuated radial width is R_out - R_in = 2 w la lp / (la + lp) (la = lambda_par,
lp = lambda_perp). A uniform strip of director psi has kg = 0 and actuated width
w sqrt(la^2 sin^2 psi + lp^2 cos^2 psi).
Flank 1 is regions[0] (y > 0), flank 2 is regions[1] (y < 0); the interface is y = 0.
"""
from __future__ import annotations

import numpy as np
from shapely.geometry import Point, Polygon, box

from fabkit.lce.field import DirectorField


def arc_kg(la, lp, w):
    """(kg at the psi=pi/2 edge, kg at the psi=0 edge) of an arc strip of width w."""
    return (lp ** 2 - la ** 2) / (2 * w * la * lp ** 2), (la ** 2 - lp ** 2) / (2 * w * la ** 2 * lp)


def arc_width(la, lp, w):
    return 2 * w * la * lp / (la + lp)


def psi_arc(s, w):
    """Arc pattern with s = distance from its psi = pi/2 edge."""
    return 0.5 * np.arccos(np.clip(1 - 2 * s / w, -1, 1))


def disc(kind: str, radius: float = 4.0) -> DirectorField:
    dom = Point(0, 0).buffer(radius, 64)
    if kind == "azimuthal":
        ang = lambda x, y: np.arctan2(y, x) + np.pi / 2
    else:
        ang = lambda x, y: np.arctan2(y, x)
    return DirectorField(dom, ang, meta={"pattern": kind})


def icf_strip(cls: str, la: float, lp: float, w: float = 5.0, length: float = 30.0) -> DirectorField:
    """Homogeneous ICF strip [0, L] x [-w, w] with the interface on y = 0."""
    kout, kin = arc_kg(la, lp, w)
    wa = arc_width(la, lp, w)
    # flank 1 (y > 0) is always an arc strip; how it meets the interface sets the class
    if cls == "S+":      # both arcs meet on their psi = pi/2 edges (mirror images)
        f1 = lambda y: psi_arc(y, w)
        f2 = lambda y: -psi_arc(-y, w)
        kg, widths = (kout, kout), (wa, wa)
    elif cls == "S-":    # both arcs meet on their psi = 0 edges
        f1 = lambda y: psi_arc(w - y, w)
        f2 = lambda y: -psi_arc(w + y, w)
        kg, widths = (kin, kin), (wa, wa)
    elif cls == "A+":    # arc psi = pi/2 edge + uniform psi = pi/2
        f1 = lambda y: psi_arc(y, w)
        f2 = lambda y: np.full_like(y, np.pi / 2)
        kg, widths = (kout, 0.0), (wa, la * w)
    elif cls == "A-":    # arc psi = 0 edge + uniform psi = 0
        f1 = lambda y: psi_arc(w - y, w)
        f2 = lambda y: np.zeros_like(y)
        kg, widths = (kin, 0.0), (wa, lp * w)
    else:
        raise ValueError(cls)

    def ang(x, y):
        y = np.asarray(y, float) + 0 * np.asarray(x, float)
        return np.where(y >= 0, f1(np.clip(y, 0, w)), f2(np.clip(y, -w, 0)))

    dom = box(0, -w, length, w)
    iface = (np.array([[0.0, 0.0], [length, 0.0]]),)
    regions = (("flank1", box(0, 0, length, w)), ("flank2", box(0, -w, length, 0)))
    return DirectorField(dom, ang, iface, regions, kg, widths, cls, {"pattern": cls, "width": w})


def gripper(arm_width: float = 12.0, span: float = 60.0) -> DirectorField:
    """Cross of four arms; each arm is an A+ fold along its centre line (arc half + uniform half)."""
    h = arm_width / 2
    s = span / 2
    arms = [box(-s, -h, s, h), box(-h, -s, h, s)]
    dom = arms[0].union(arms[1])

    def ang(x, y):
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        # local arm frame: u along the arm, v across it (v > 0 is the arc half)
        along_x = np.abs(y) <= np.abs(x)
        v = np.where(along_x, y * np.sign(x + 1e-300), -x * np.sign(y + 1e-300))
        base = np.where(along_x, np.where(x >= 0, 0.0, np.pi), np.where(y >= 0, np.pi / 2, -np.pi / 2))
        loc = np.where(v >= 0, psi_arc(np.clip(v, 0, h), h), np.pi / 2)
        return base + loc

    ifs = tuple(np.array(p, float) for p in ([[h, 0], [s, 0]], [[-h, 0], [-s, 0]], [[0, h], [0, s]], [[0, -h], [0, -s]]))
    return DirectorField(dom, ang, ifs, (), None, None, None, {"pattern": "gripper"})
