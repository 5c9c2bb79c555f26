"""paths.csv and Vector Slicer path CSV: round trips, pixel scaling, malformed files; the stage."""

import math

import numpy as np
import pytest
from toolpath_fields import strip

from fabkit import spec
from fabkit.errors import SpecError
from fabkit.io import paths_io
from fabkit.lce import slicer
from fabkit.runner import run_stage
from fabkit.stages.base import StageResult

LAYERS = [
    [np.array([[0.0, 0.0], [1.25, 0.5], [2.0, 0.75]]), np.array([[3.0, 1.0], [3.1, 2.123456]])],
    [np.array([[2.0, 0.75], [0.0, 0.0]])],
]


def test_paths_csv_round_trip(tmp_path):
    paths_io.write_paths_csv(tmp_path / "p.csv", LAYERS)
    assert (tmp_path / "p.csv").read_text().splitlines()[:2] == ["layer,path,x,y", "0,0,0.000000,0.000000"]
    back = paths_io.read_paths_csv(tmp_path / "p.csv")
    assert [len(l) for l in back] == [2, 1]
    for a, b in zip([p for l in LAYERS for p in l], [p for l in back for p in l]):
        assert np.allclose(a, b, atol=5e-7)


def test_vector_slicer_round_trip_within_half_pixel(tmp_path):
    d, px = 0.2, 20
    paths_io.write_vector_slicer_csv(tmp_path / "vs.csv", LAYERS, d, px, origin=(-0.2, -0.2))
    text = (tmp_path / "vs.csv").read_text().splitlines()
    assert (
        text[0] == "# Print diameter: 20"
        and text[1] == "# Start of pattern"
        and text[-1] == "# End of pattern"
    )
    assert text[2].split(",")[:2] == ["20", "20"]  # (0, 0) mm is 0.2 mm = 20 px from the origin
    back, dia = paths_io.read_vector_slicer_csv(tmp_path / "vs.csv", d, origin=(-0.2, -0.2))
    assert dia == px and len(back) == 2
    for a, b in zip([p for l in LAYERS for p in l], [p for l in back for p in l]):
        assert a.shape == b.shape and np.abs(a - b).max() <= 0.5 * d / px + 1e-12


@pytest.mark.parametrize(
    "text,msg",
    [
        ("x,y\n1,2\n", "layer,path,x,y"),
        ("layer,path,x,y\n0,0,1\n", "line 2"),
        ("layer,path,x,y\n0,0,nan,1\n", "non-finite"),
    ],
)
def test_paths_csv_errors(tmp_path, text, msg):
    (tmp_path / "bad.csv").write_text(text)
    with pytest.raises(SpecError, match=msg):
        paths_io.read_paths_csv(tmp_path / "bad.csv")


@pytest.mark.parametrize(
    "text,msg",
    [
        ("# Start of pattern\n1,2,3,4\n# End of pattern\n", "Print diameter"),
        ("# Print diameter: 9\n1,2,3,4\n", "outside"),
        ("# Print diameter: 9\n# Start of pattern\n1,2,3\n# End of pattern\n", "odd"),
        ("# Print diameter: 9\n# Start of pattern\n1,2,3,4\n", "End of pattern"),
    ],
)
def test_vector_slicer_errors(tmp_path, text, msg):
    (tmp_path / "bad.csv").write_text(text)
    with pytest.raises(SpecError, match=msg):
        paths_io.read_vector_slicer_csv(tmp_path / "bad.csv", 0.2)


def _recipe(**tp):
    return spec.build(
        {
            "name": "tp",
            "fold": {"lce": {"pattern": "S+", "width": 2.0}, "length": 4.0},
            "print": {"layers": 2, "line_width": 0.25},
            "toolpath": {"plot": False, **tp},
            "stages": ["director", "toolpath"],
        }
    )


def test_stage_writes_files_summary_and_is_deterministic(tmp_path):
    fld = strip("S+", 2.0, 4.0)
    outs = []
    for k in range(2):
        out = tmp_path / str(k)
        out.mkdir()
        res = run_stage("toolpath", _recipe(), out, {"director": StageResult(data=fld)})
        outs.append(out)
    assert set(res.files) == {"paths.csv", "paths_vector_slicer.csv"}
    s = res.summary["toolpath"]
    for key in (
        "mean_angle_error_deg",
        "frac_length_over_10deg",
        "coverage",
        "overlap",
        "paths",
        "printed_length",
        "travel_length",
    ):
        assert np.isfinite(s[key])
    assert 0.85 < s["coverage"] <= 1 and s["paths"] == sum(len(l) for l in res.data.layers)
    for name in res.files:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes()
    back = paths_io.read_paths_csv(outs[0] / "paths.csv")
    assert len(back) == 2 and sum(len(l) for l in back) == s["paths"]


def test_stage_needs_director(tmp_path):
    with pytest.raises(SpecError, match="director"):
        run_stage("toolpath", _recipe(), tmp_path, {})
    with pytest.raises(SpecError, match="layer_mode"):
        _recipe(layer_mode="zigzag")


def test_stage_evenly_spaced_method(tmp_path):
    fld = strip("S+", 2.0, 4.0)
    r = _recipe(method="evenly_spaced", starts=2)
    res = run_stage("toolpath", r, tmp_path, {"director": StageResult(data=fld)})
    s = res.summary["toolpath"]
    # steering turns paths at most 8 deg off the director
    assert 0.85 < s["coverage"] <= 1 and s["mean_angle_error_deg"] < 8.0
    # the recipe keys reach the slicer: the same call by hand gives the same paths
    by_hand = slicer.SliceSettings(
        line_width=0.25,
        layers=2,
        layer_mode="stagger",
        method="evenly_spaced",
        step=0.05,
        grid=0.25,
        stop=0.55,
        seed=0.6,
        min_length=3 * 0.25,
        tolerance=0.002,
        steer_max=math.radians(8.0),
        stride=8,
        edge=math.radians(10.0),
        test=0.55,
        starts=2,
        front_seed=0.95,
        ramp=10.0,
        end_reach=1.5,
        end_overhang=0.1,
        through_gap_weight=3.0,
    )
    ref = slicer.slice_field(fld, by_hand)
    assert [len(lay) for lay in res.data.layers] == [len(lay) for lay in ref.layers]
    assert all(np.array_equal(a, b) for x, y in zip(res.data.layers, ref.layers) for a, b in zip(x, y))
    with pytest.raises(SpecError, match="method"):
        _recipe(method="spiral")


def test_stage_writes_defect_maps_and_stack_figures(tmp_path):
    r = spec.build(
        {
            "name": "tp",
            "fold": {"lce": {"pattern": "S+", "width": 1.0}, "length": 3.0},
            "print": {"layers": 2, "line_width": 0.2},
            "stages": ["director", "toolpath"],
        }
    )
    dr = run_stage("director", r, tmp_path, {})
    res = run_stage("toolpath", r, tmp_path, {"director": dr})
    for name in ("paths_layer1_defects.png", "paths_layer2_defects.png", "paths_defects_all.png"):
        assert name in res.files and (tmp_path / name).stat().st_size > 1000
    s = res.summary["toolpath"]
    assert s["layer_mode"] == "stagger" and s["distinct_layers"] == 2
    assert 0 <= s["empty_all_layers"] <= 1 - s["worst_coverage"] + 1e-12
    assert 0 <= s["overlap_all_layers"] <= s["worst_overlap"] + 1e-12
