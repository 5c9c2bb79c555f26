"""Job preview PNG (paths coloured by layer, travel dashed, priming and cleaning marked) and the
short text report of a G-code job."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from fabkit.io.common import write_text
from fabkit.io.plots import figure, save


def write_job_png(path: Path, job, title: str = "") -> str:
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    from fabkit.lce.job import CLEAN, G1, PATTERN, PRIME, TRAVEL

    start = np.vstack([[0.0, 0.0, job.params.safe_z], job.xyz[:-1]])
    seg = np.stack([start[:, :2], job.xyz[:, :2]], axis=1)
    moved = np.any(seg[:, 0] != seg[:, 1], axis=1)
    fig = figure(7.0, 5.5)
    ax = fig.add_subplot()
    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    n_layers = max(1, int(job.layer.max()) + 1)
    trav = moved & (job.role == TRAVEL) & (np.arange(job.n_moves) > 0)
    high = trav & (np.minimum(start[:, 2], job.xyz[:, 2]) >= job.params.safe_z - 1e-9)
    ax.add_collection(LineCollection(seg[trav & ~high], colors="0.55", linewidths=0.5, linestyles=(0, (3, 2))))
    ax.add_collection(LineCollection(seg[high], colors="0.8", linewidths=0.5, linestyles=(0, (1, 2))))
    pat = moved & (job.role == PATTERN) & (job.code == G1)
    ax.add_collection(LineCollection(seg[pat], colors=cmap(job.layer[pat] / max(1, n_layers - 1)), linewidths=0.7))
    for role, colour in ((PRIME, "tab:red"), (CLEAN, "tab:orange")):
        m = moved & (job.role == role)
        ax.add_collection(LineCollection(seg[m], colors=colour, linewidths=1.2))
    for o in job.objects:
        if o["kind"] == "sample":
            x0, y0, x1, y1 = o["bbox"]
            ax.text(x0, y1, o["name"], fontsize=5, va="bottom", color="0.3")
    handles = [Line2D([], [], color=cmap(0.0), label="layer 0")]
    if n_layers > 1:
        handles.append(Line2D([], [], color=cmap(1.0), label=f"layer {n_layers - 1}"))
    handles += [Line2D([], [], color="tab:red", lw=1.2, label="priming line"),
               Line2D([], [], color="tab:orange", lw=1.2, label="cleaning"),
               Line2D([], [], color="0.55", ls=(0, (3, 2)), label="travel"),
               Line2D([], [], color="0.8", ls=(0, (1, 2)), label="travel at safe Z")]
    ax.legend(handles=handles, fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.8)
    e = job.stats["extrusion_bounds"]
    pad = 0.05 * max(e[3] - e[0], e[4] - e[1], 1.0)
    ax.set_xlim(e[0] - pad, e[3] + pad)
    ax.set_ylim(e[1] - pad, e[4] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("bed x (mm)")
    ax.set_ylabel("bed y (mm)")
    st = job.stats
    ax.set_title(title or f"{job.name}: {st['samples']} sample(s), {st['layers']} layer(s), "
                 f"{st['time_s'] / 60:.1f} min, {st['volume_ul']:.1f} uL", fontsize=8)
    fig.tight_layout()
    return save(fig, path)


def report_text(job, gcode_name: str, checks: dict | None = None) -> str:
    st, p = job.stats, job.params
    b = st["bounds"]
    e = st["extrusion_bounds"]
    out = [f"G-code job {job.name} -> {gcode_name}",
           f"estimated time   {st['time_s']:.1f} s ({st['time_s'] / 60:.2f} min, motion only)",
           f"volume           {st['volume_ul']:.3f} uL = pattern {st['volume_pattern_ul']:.3f} + priming lines "
           f"{st['volume_prime_line_ul']:.3f} + cleaning {st['volume_clean_ul']:.3f} + prime {st['volume_prime_ul']:.3f}",
           f"pulses           {st['pulses']} ({p.pulses_per_ul:g} pulses/uL; prime {st['prime_pulses']} in {st['prime_words']} word(s))",
           f"extruded length  {st['extruded_length']:.3f} mm (pattern {st['pattern_length']:.3f} mm)",
           f"bounds           X {b[0]:.3f}..{b[3]:.3f}  Y {b[1]:.3f}..{b[4]:.3f}  Z {b[2]:.3f}..{b[5]:.3f} mm",
           f"extrusion        X {e[0]:.3f}..{e[3]:.3f}  Y {e[1]:.3f}..{e[4]:.3f}  Z {e[2]:.3f}..{e[5]:.3f} mm",
           f"layers           {st['layers']} at Z " + " ".join(f"{z:.3f}" for z in st["layer_z"]),
           f"settings         {p.line_width:g} mm lines, {p.temperature:g} C, UV {p.uv_percent:g} %, "
           f"travel {p.travel_feed:g} mm/min, safe Z {p.safe_z:g} mm",
           "", "objects (print order):"]
    for o in job.objects:
        x0, y0, x1, y1 = o["bbox"]
        out.append(f"  {o['kind']:6s} {o['name']:28s} X {x0:.3f}..{x1:.3f} Y {y0:.3f}..{y1:.3f} top {o['top']:.3f} "
                   f"feed {o['feed']:g}")
    if checks:
        out += ["", "re-read from the file (fabkit.io.gcode_reader):"]
        out += [f"  {k:24s} {v}" for k, v in checks.items()]
    return "\n".join(out) + "\n"


def write_job_report(path: Path, job, gcode_name: str, checks: dict | None = None) -> str:
    return write_text(path, report_text(job, gcode_name, checks))
