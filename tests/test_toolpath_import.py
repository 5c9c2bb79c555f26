"""Imported Vector Slicer patterns (tests/data/vector_slicer/, written by
toolpath_fields.write_vs_pattern in Vector Slicer's own format): the mask outline is one clean
polygon, merged exactly and smoothed to the pixel scale, and the slicer fills it."""

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from toolpath_fields import VS_DISKS, slice_settings

from fabkit.lce import path_quality as pq
from fabkit.lce import slicer
from fabkit.lce import vector_slicer_io as VS

DATA = Path(__file__).parent / "data" / "vector_slicer"


def _ring_count(geom):
    return sum(1 + len(p.interiors) for p in shapely.get_parts(geom))


@pytest.mark.parametrize("kind", VS_DISKS)
def test_imported_disk_outline_is_one_clean_polygon(kind):
    f = VS.read_pattern(DATA / kind, 0.1)
    dom = f.domain
    assert dom.geom_type == "Polygon" and dom.is_valid and len(dom.interiors) == 0
    # the pixel staircase is smoothed: within a pixel of the r = 5 circle (centre (5, 5)), few corners
    r = np.hypot(*(np.asarray(dom.exterior.coords) - 5.0).T)
    assert np.abs(r - 5.0).max() < 0.1 * math.sqrt(2)
    assert len(dom.exterior.coords) < 0.5 * 4 * 5.0 / 0.1 * 4
    assert dom.area == pytest.approx(math.pi * 25, rel=0.01)
    # the inset stays one piece: no wall inside the disk
    assert dom.buffer(-0.1).geom_type == "Polygon"


def test_pixel_mask_merged_exactly_with_holes_and_corners():
    p = 0.2 / 9  # Vector Slicer's pixel: not a binary fraction
    m = np.zeros((40, 30), bool)
    m[2:38, 3:27] = True
    m[10:20, 10:20] = False  # a hole
    dom = VS.mask_polygon(m, p)
    assert dom.geom_type == "Polygon" and _ring_count(dom) == 2
    # a rectangle's corners stay where the pixel squares put them, the area is exact
    assert dom.area == pytest.approx((36 * 24 - 100) * p * p, rel=1e-12)
    assert dom.bounds == pytest.approx((1.5 * p, 2.5 * p, 37.5 * p, 26.5 * p), abs=1e-12)
    # two pieces stay two polygons
    m[20:22, :] = False
    assert len(shapely.get_parts(VS.mask_polygon(m, p))) == 2


def test_imported_cross_outline_keeps_its_corners():
    f = VS.read_pattern(DATA / "cross", 0.25)
    dom = f.domain
    assert dom.geom_type == "Polygon" and len(dom.interiors) == 0
    assert len(dom.exterior.coords) - 1 == 12  # the cross's 12 corners, nothing else
    assert dom.area == pytest.approx(2 * 48.25 * 12.25 - 12.25**2, rel=1e-9)


@pytest.mark.parametrize("kind", VS_DISKS)
def test_imported_disks_are_filled(kind):
    f = VS.read_pattern(DATA / kind, 0.1)
    d = 0.4
    tp = slicer.slice_field(f, slice_settings(d))
    q = pq.layer_quality(f, tp.layers[0], d)
    # coarse lines (25 across): method auto picks the front, whose steering keeps the spacing where
    # the lines splay, at up to 5 deg of angle error
    assert tp.settings.method == "evenly_spaced"
    assert q["coverage"] > 0.92 and q["overlap"] < 0.14 and q["mean_angle_error_deg"] < 5.0
    if kind == "azimuthal":  # the inset rim ring and the loops inside it printed as one spiral
        assert q["paths"] == 1 and q["coverage"] > 0.985 and q["overlap"] < 0.001
