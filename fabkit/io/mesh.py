"""Triangle-mesh writers: PLY (ASCII), OBJ, STL (ASCII). Fixed float formatting, so files are reproducible."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from fabkit.io.common import require_finite, write_text

_F = "%.9g"


def _rows(a: np.ndarray, fmt: str) -> str:
    return "\n".join(" ".join(fmt % x for x in row) for row in a)


def write_ply(path: Path, vertices: np.ndarray, faces: np.ndarray, comment: str = "fabkit") -> str:
    require_finite(str(path), vertices)
    head = ["ply", "format ascii 1.0", f"comment {comment}", f"element vertex {len(vertices)}",
            "property float x", "property float y", "property float z", f"element face {len(faces)}",
            "property list uchar int vertex_indices", "end_header"]
    body = _rows(vertices, _F) + "\n" + "\n".join("3 %d %d %d" % tuple(f) for f in faces)
    return write_text(path, "\n".join(head) + "\n" + body + "\n")


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray, comment: str = "fabkit") -> str:
    require_finite(str(path), vertices)
    text = f"# {comment}\n" + "\n".join("v " + " ".join(_F % x for x in v) for v in vertices) + "\n"
    text += "\n".join("f %d %d %d" % tuple(f + 1) for f in faces) + "\n"
    return write_text(path, text)


def write_stl(path: Path, vertices: np.ndarray, faces: np.ndarray, name: str = "fabkit") -> str:
    require_finite(str(path), vertices)
    tri = vertices[faces]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ln = np.linalg.norm(nrm, axis=1, keepdims=True)
    nrm = np.divide(nrm, ln, out=np.zeros_like(nrm), where=ln > 0)
    out = [f"solid {name}"]
    for nv, t in zip(nrm, tri):
        out.append("facet normal " + " ".join(_F % x for x in nv))
        out.append("outer loop")
        out.extend("vertex " + " ".join(_F % x for x in p) for p in t)
        out.append("endloop")
        out.append("endfacet")
    out.append(f"endsolid {name}")
    return write_text(path, "\n".join(out) + "\n")


WRITERS = {"ply": write_ply, "obj": write_obj, "stl": write_stl}


def write_mesh(path: Path, vertices, faces, fmt: str) -> str:
    return WRITERS[fmt](Path(path), np.asarray(vertices, float), np.asarray(faces, int))


def read_ply(path: Path):
    """Reader for the ASCII PLY written above (used by tests)."""
    lines = Path(path).read_text().splitlines()
    nv = int(next(x for x in lines if x.startswith("element vertex")).split()[-1])
    nf = int(next(x for x in lines if x.startswith("element face")).split()[-1])
    start = lines.index("end_header") + 1
    v = np.array([[float(t) for t in x.split()] for x in lines[start:start + nv]])
    f = np.array([[int(t) for t in x.split()[1:]] for x in lines[start + nv:start + nv + nf]])
    return v, f
