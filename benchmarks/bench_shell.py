"""Shell predictor benchmark: run times (targets: S+ 30 x 10 mm at ~2 000 triangles <= 5 s, gripper
at ~5 000 triangles <= 8 s, <= 30 s with self-contact), validation against closed forms, thickness
scaling and mesh convergence with the observed order. Times are wall seconds and the process's CPU
seconds (the machine is shared: CPU is the steadier figure).

    python benchmarks/bench_shell.py            # full tables (a few minutes)
    python benchmarks/bench_shell.py --quick    # reduced version (seconds)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from shell_patterns import disc, gripper, strip  # noqa: E402

from fabkit.mechanics.energy import Material  # noqa: E402
from fabkit.mechanics.equilibrium import homogeneous  # noqa: E402
from fabkit.shell import measure  # noqa: E402
from fabkit.shell.predict import predict  # noqa: E402

TOLUENE, THERMAL = (0.9, 2.4), (0.5, 1.33)


def timed(f, *a, **k):
    t0 = time.perf_counter()
    p = f(*a, **k)
    return p, time.perf_counter() - t0


def cpu_timed(f, *a, **k):
    """(result, wall seconds, CPU seconds of this process)."""
    c0 = time.process_time()
    p, s = timed(f, *a, **k)
    return p, s, time.process_time() - c0


def theory(f, t):
    th = homogeneous(*f.fold_kappa_g, *f.fold_widths, "lce", t, Material(1.0))
    return float(np.ravel(th.kappa)[0]), float(np.ravel(th.alpha[0])[0]), float(np.ravel(th.alpha[1])[0])


def speed(quick):
    print("\n## Run times (predict: mesh + solve + measure; 2 cores shared)")
    head = ("triangles", "newton", "residual", "energy", "wall s", "CPU s", "target")
    print(f"{'case':34s} " + " ".join(f"{x:>9s}" for x in head))
    sp = strip("S+", *TOLUENE, 5.0, 30.0)
    cases = [
        ("S+ 30x10 mm, toluene, t=0.4", sp, TOLUENE, 1.2 if quick else 0.62, 5.0),
        ("S+ as lce_s_plus (0.5 mm mesh)", sp, TOLUENE, None if quick else 0.5, None),
        ("gripper 4 arms, thermal, t=0.4", gripper(*THERMAL), THERMAL, 2.0 if quick else 0.8, 8.0),
    ]
    for name, f, lam, h, target in cases:
        if h is None:
            continue
        p, s, cpu = cpu_timed(predict, f, *lam, 0.4, 1.0, mesh_size=h)
        r = p.result
        goal = "-" if quick or target is None else f"<= {target:g}"
        row = (len(p.mesh.triangles), r.iterations, f"{r.residual:.1e}", f"{r.energy:.6f}")
        row += (f"{s:.2f}", f"{cpu:.2f}")
        print(f"{name:34s} " + " ".join(f"{x!s:>9s}" for x in (*row, goal)))
        if name.startswith("gripper"):
            k = [fo["kappa"] for fo in p.folds if fo is not None]
            print(f"{'':34s} arm folds: {len(k)}, fold-line kappa {np.mean(k):.4f} +- {np.std(k):.1e} /mm")


def cones(quick):
    print("\n## +1 defect discs (default mesh 0.5 mm, t = 0.1 mm, mu = 1)")
    print(
        f"{'pattern':10s} {'lambdas':>10s} {'R':>4s} {'measured':>9s} {'closed form':>11s} {'error':>8s} {'tol':>5s}"
    )
    rows = [("azimuthal", (0.9, 1.3), 4.0), ("radial", (0.9, 1.3), 6.0)]
    if not quick:
        rows += [("azimuthal", TOLUENE, 6.0), ("azimuthal", THERMAL, 6.0)]
    for kind, lam, R in rows:
        p = predict(disc(kind, R), *lam, 0.1, 1.0, mesh_size=0.5)
        q = measure.ring_ratio(p.mesh.points, p.mesh.triangles, p.result.X, 0.3 * R, 0.75 * R)
        if kind == "azimuthal":  # sin(half-angle)
            m, c, tol = q, lam[0] / lam[1], "1 %"
        else:  # angle excess
            m, c, tol = 2 * np.pi * (q - 1), 2 * np.pi * (lam[1] / lam[0] - 1), "2 %"
        print(f"{kind:10s} {lam[0]:4g}/{lam[1]:<5g} {R:4g} {m:9.4f} {c:11.4f} {m / c - 1:+8.2%} {tol:>5s}")


def strips(quick):
    print("\n## Homogeneous ICF strips vs the 1D LCE theory (w = 5 mm, L = 15 mm, toluene, t = 0.4 mm)")
    print(
        f"{'class':5s} {'kappa sim':>9s} {'theory':>7s} {'err':>7s} {'a1 sim':>7s} {'theory':>7s} {'a2 sim':>7s} "
        f"{'theory':>7s} {'fold sim':>8s} {'theory':>7s}"
    )
    h = 1.0 if quick else 0.5
    for cls in ("S+",) if quick else ("S+", "S-", "A+", "A-"):
        f = strip(cls, *TOLUENE, 5.0, 15.0)
        p = predict(f, *TOLUENE, 0.4, 1.0, mesh_size=h)
        fo = p.folds[0]
        k, a1, a2 = theory(f, 0.4)
        print(
            f"{cls:5s} {fo['kappa']:9.4f} {k:7.4f} {fo['kappa'] / k - 1:+7.1%} {fo['alpha1']:7.3f} {a1:7.3f} "
            f"{fo['alpha2']:7.3f} {a2:7.3f} {fo['fold_angle']:8.3f} {a1 - a2:7.3f}"
        )
    print("(A-: the closed form is clipped at the kinematic bound, flank 2 folded flat: alpha2 = -pi ~ +pi)")


def thickness(quick):
    print(
        "\n## Thickness scaling kappa ~ t^(-1/7) (S+, lambdas 0.9/1.5, w = 5 mm, L = 15 mm, schedules 1 and 3 steps)"
    )
    print(f"{'t (mm)':>7s} {'kappa sim':>9s} {'theory':>7s} {'err':>7s} {'local exponent':>15s}")
    f = strip("S+", 0.9, 1.5, 5.0, 15.0)
    ts = (0.126, 0.4) if quick else (0.04, 0.126, 0.4)
    prev = None
    for t in ts:
        p = predict(
            f, 0.9, 1.5, t, 1.0, mesh_size=0.8 if quick else 0.5, interface_size=0.3, schedules=(1, 3)
        )
        k = p.folds[0]["kappa"]
        kt = theory(f, t)[0]
        ex = "" if prev is None else f"{np.log(k / prev[1]) / np.log(t / prev[0]):+15.3f}"
        print(f"{t:7.3f} {k:9.4f} {kt:7.4f} {k / kt - 1:+7.1%} {ex:>15s}")
        prev = (t, k)
    print(f"(theory exponent {-1 / 7:+.3f}; the closed form is asymptotic in t / R)")


def convergence(quick):
    print("\n## Mesh convergence (S+ as above, t = 0.4; cone 0.9/1.3, R = 4; sizes in ratio sqrt 2)")
    hs = (0.707, 0.5, 0.354) if not quick else (1.4, 1.0, 0.707)
    rows = []
    f = strip("S+", *TOLUENE, 5.0, 15.0)
    for h in hs:
        p = predict(f, *TOLUENE, 0.4, 1.0, mesh_size=h)
        c = predict(disc("azimuthal", 4.0), 0.9, 1.3, 0.1, 1.0, mesh_size=h)
        q = measure.ring_ratio(c.mesh.points, c.mesh.triangles, c.result.X, 1.2, 3.0)
        rows.append(
            (
                h,
                len(p.mesh.triangles),
                p.folds[0]["kappa"],
                p.folds[0]["fold_angle"],
                len(c.mesh.triangles),
                q,
            )
        )
    print(
        f"{'h (mm)':>7s} {'tris':>6s} {'S+ kappa':>9s} {'fold angle':>10s} {'cone tris':>9s} {'sin phi':>8s}"
    )
    for r in rows:
        print(f"{r[0]:7.3f} {r[1]:6d} {r[2]:9.5f} {r[3]:10.5f} {r[4]:9d} {r[5]:8.5f}")
    rr = hs[0] / hs[1]
    for j, name in ((2, "S+ kappa"), (3, "fold angle"), (5, "sin phi")):
        d1, d2 = rows[0][j] - rows[1][j], rows[1][j] - rows[2][j]
        if d1 * d2 > 0:
            order = np.log(d1 / d2) / np.log(rr)
            extra = rows[2][j] - d2 / (rr**order - 1)  # Richardson
            print(
                f"observed order ({name}): {order:.2f}   (differences {d1:+.2e}, {d2:+.2e}; extrapolated {extra:.5f})"
            )
        else:
            print(
                f"observed order ({name}): n/a, differences change sign ({d1:+.2e}, {d2:+.2e}): "
                f"converged to ~{abs(d2):.0e}"
            )
    print(f"(sin phi closed form {0.9 / 1.3:.5f})")


def contact(quick):
    print("\n## Self-contact (gripper, thermal, t = 0.4; independent triangle-triangle intersection count)")
    head = ("case", "triangles", "newton", "pairs", "min gap", "crossing", "wall s", "CPU s")
    print(f"{head[0]:14s} " + " ".join(f"{x:>9s}" for x in head[1:]))
    from shell_patterns import intersecting_pairs

    from fabkit.shell.predict import Actions

    h = 1.6 if quick else 0.8
    for name, a in (("no contact", None), ("self-contact", Actions(self_contact=True))):
        p, s, cpu = cpu_timed(predict, gripper(*THERMAL), *THERMAL, 0.4, 1.0, mesh_size=h, actions=a)
        c = p.contact
        npair, gap = (len(c.pairs), c.gaps.min() if len(c.gaps) else np.nan) if c is not None else (0, np.nan)
        cross = len(intersecting_pairs(p.result.X, p.mesh.triangles))
        row = (len(p.mesh.triangles), p.result.iterations, npair, f"{gap:.3f}", cross)
        row += (f"{s:.1f}", f"{cpu:.1f}")
        print(f"{name:14s} " + " ".join(f"{x!s:>9s}" for x in row))


def press(quick):
    """A sphere moved up under the free end of a flat strip clamped at x < 1 mm: the force holding it
    (the contact penalty's reaction) against the cantilever's 3 E I delta / l^3 (E = 3 mu, l = 18 mm)."""
    print("\n## Sphere pressed under a cantilever strip (20 x 2 mm, t = 0.2, mu = 1) vs 3 E I d / l^3")
    from shapely.geometry import box

    from fabkit.lce.field import DirectorField
    from fabkit.shell.experiments import Ramp, pressing_force, run_ramp
    from fabkit.shell.predict import Actions

    L, W, t, R = 20.0, 2.0, 0.2, 2.0
    EI = 3 * 1.0 * W * t**3 / 12
    head = ("mesh mm", "triangles", "lift mm", "force N", "beam N", "err", "press N", "wall s")
    print(" ".join(f"{x:>10s}" for x in head))
    for h in (0.7,) if quick else (1.0, 0.7, 0.5):
        t0 = time.perf_counter()
        f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
        a = Actions(sphere=(L - 1.0, 0.0, -(R + 0.5 * t + 0.01), R))
        p = predict(f, 1.0, 1.0, t, 1.0, mesh_size=h, perturbation=1e-6, actions=a)
        ramp = Ramp("sphere", 0.5, steps=1, hold=(-20.0, 0.0, 21.0), direction=(0, 0, 1))
        c = run_ramp(p, 1.0, 1.0, 1.0, ramp, p.external)
        tip = np.abs(p.mesh.points[:, 0] - (L - 1.0)) < 0.4
        delta = float(np.mean(c.X[tip, 2] - p.result.X[tip, 2]))
        beam = 3 * EI * delta / 18.0**3
        pn = pressing_force(p.external.contact, c.X, p.external.contact.obstacles[0])
        row = (f"{h:g}", str(len(p.mesh.triangles)), f"{delta:.4f}", f"{c.force[-1]:.3e}", f"{beam:.3e}")
        row += (f"{c.force[-1] / beam - 1:+.1%}", f"{pn:.3e}", f"{time.perf_counter() - t0:.1f}")
        print(" ".join(f"{x:>10s}" for x in row))


def gradient(quick):
    print(
        "\n## Actuation gradient through the thickness (g: top-face stimulus minus bottom's, over the mid's):"
        " a free strip (director along it) curls at the natural curvature, -l'/l along each direction,"
        " l' = g (l - 1) / t"
    )
    from shapely.geometry import box

    from fabkit.lce.field import DirectorField

    head = ("lambdas", "g", "L x w mm", "w^2 k/t", "h mm", "tris", "kappa sim", "closed form", "err", "limit")
    print(" ".join(f"{x:>11s}" for x in head))
    t = 0.2
    cases = [((0.8, 1.0), 0.2, 10.0, 2.0, h) for h in ((1.0,) if quick else (1.0, 0.5, 0.25))]
    cases += [((0.8, 1.0), -0.2, 10.0, 2.0, 1.0)]
    if not quick:  # both directions actuated: a narrow strip takes both, a wide one a cylinder (plate)
        cases += [(THERMAL, 0.1, 12.0, 0.6, 0.15), (THERMAL, 0.1, 12.0, 6.0, 0.5)]
    for lam, g, length, w, h in cases:
        f = DirectorField(box(0, 0, length, w), lambda x, y: np.zeros(np.broadcast(x, y).shape))
        p = predict(f, *lam, t, 1.0, mesh_size=h, actuation_gradient=g)
        P, X = p.mesh.points, p.result.X
        centre, R, _, _ = measure.fit_circle(X[np.abs(P[:, 1] - w / 2) < 0.3 * h + 0.05])
        k1, k2 = (-g * (v - 1) / (t * v) for v in lam)
        narrow = w * w * abs(k1) / t < 10
        # a wide strip bends into a cylinder along the director: kappa = k1 + nu k2 with nu = 1/2
        closed, limit = (k1, "narrow") if narrow else (k1 + k2 / 2, "plate")
        limit = "exact" if k2 == 0 else limit
        kappa = np.sign(centre[2] - X[:, 2].mean()) / R  # > 0: curls towards the top face
        row = (f"{lam[0]:g}/{lam[1]:g}", f"{g:+g}", f"{length:g} x {w:g}", f"{w * w * abs(k1) / t:.3g}")
        row += (f"{h:g}", str(len(p.mesh.triangles)), f"{kappa:.4f}", f"{closed:.4f}")
        row += (f"{kappa / closed - 1:+.2%}", limit)
        print(" ".join(f"{x:>11s}" for x in row))
    print(
        "(exact: l_perp = 1, no natural curvature across, a cylinder of k1 = -l_par'/l_par costs nothing;"
        " narrow: the strip takes k1 along and k2 = -l_perp'/l_perp across (little stretch); plate: a wide"
        " strip is a cylinder of k1 + k2 / 2 (nu = 1/2); kappa > 0: curls towards the top face)"
    )


def tensile_classes(quick):
    print(
        "\n## Tensile tests of the four classes (LCE strips w = 5 mm, L = 10 mm, toluene, t = 0.4,"
        " mu = 1 MPa; 1 mm tethers at the fold-line ends pulled apart until the line's slack"
        " + 5 % is taken up)"
    )
    from fabkit.shell.experiments import tensile, tensile_figures

    head = ("class", "tris", "k0/kb", "k0 N/mm", "lock mm", "lock N", "locked N/mm", "end mm", "end N")
    head += ("chord/len", "out-of-plane", "buckle N", "s")
    print(" ".join(f"{x:>11s}" for x in head))
    h, steps = (1.2, 5) if quick else (0.7, 10)
    for cls in ("S+", "S-", "A+", "A-"):
        t0 = time.perf_counter()
        f = strip(cls, *TOLUENE, 5.0, 10.0)
        p = predict(f, *TOLUENE, 0.4, 1.0, mesh_size=h)
        curve, line = tensile(p, *TOLUENE, 1.0, steps=steps)
        fig = tensile_figures(curve, line, max(map(abs, f.fold_kappa_g)))
        keys = ("kappa_over_bound", "stiffness", "lock_travel", "lock_force", "locked_stiffness")
        keys += ("end_travel", "end_force", "end_straightness", "max_out_of_plane")
        row = [cls, str(len(p.mesh.triangles))] + [f"{fig[k]:.4g}" for k in keys]
        row += [f"{fig['buckling_load']:.3g}" if fig["buckling_load"] is not None else "none"]
        row += [f"{time.perf_counter() - t0:.1f}" + ("" if curve.success else " (not converged)")]
        print(" ".join(f"{x:>11s}" for x in row))
    print(
        "(k0/kb: actuated fold-line curvature over the kinematic bound max|kappa_g|; lock: where it"
        " reaches the bound; out-of-plane: rms distance of the fold line to its plane / its length;"
        " buckle: > 2 %)"
    )


def heavy_elastica_tip(a: float, length: float) -> float:
    """Tip drop of a clamped heavy elastica: theta(s) down from the horizontal, EI theta'' =
    -q (l - s) cos theta, theta(0) = 0, theta'(l) = 0, a = q / EI; drop = int sin theta ds."""
    from scipy.integrate import solve_bvp

    s = np.linspace(0.0, length, 201)
    sol = solve_bvp(
        lambda s, y: np.vstack([y[1], -a * (length - s) * np.cos(y[0])]),
        lambda ya, yb: np.array([ya[0], yb[1]]),
        s,
        np.zeros((2, len(s))),
        tol=1e-8,
    )
    return float(np.trapezoid(np.sin(sol.sol(s)[0]), s))


def buckling(quick):
    print(
        "\n## Euler buckling: a flat strip (30 x 2 mm, t = 0.2, mu = 1, lambdas 0.9/1.2) pushed end to end"
        " by its end rows of nodes (hinges) vs pi^2 E I / L^2; the ramp leaves the flat saddle along its"
        " unstable mode (without that push it stays flat up to the first state)"
    )
    from shapely.geometry import box

    from fabkit.lce.field import DirectorField
    from fabkit.shell import experiments as ex

    lam, L, W, t = (0.9, 1.2), 30.0, 2.0, 0.2
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    r = float(np.hypot(20.0, W / 2)) + 1e-6  # discs beyond the ends: they take the end rows only
    ramp = ex.Ramp("grip", 0.03, 6, hold=(-20.0, 0.0, r), grip=(L + 20.0, 0.0, r), direction=(-1, 0, 0))
    euler = np.pi**2 * (3 * lam[1] * W * t**3 / 12) / (lam[0] * L) ** 2
    head = ("h mm", "tris", "buckled mm", "F/Euler", "bow mm", "elastica", "s")
    print(" ".join(f"{x:>10s}" for x in head))
    for h in (0.7,) if quick else (0.7, 0.5, 0.35):
        t0 = time.perf_counter()
        p = predict(f, *lam, t, 1.0, mesh_size=h, perturbation=1e-6)
        c = ex.run_ramp(p, *lam, 1.0, ramp)
        at = ex.summary(c)["buckled_at"]
        row = (f"{h:g}", str(len(p.mesh.triangles)), "none" if at is None else f"{at:.3g}")
        # small-bow elastica: the shortening the bow takes (travel less the elastic part) = pi^2 a^2 / (4 L)
        bent = ramp.distance - c.force[-1] * lam[0] * L / (3 * t * lam[1] * W)
        row += (f"{c.force[-1] / euler:.4f}", f"{np.abs(c.X[:, 2]).max():.3f}")
        row += (f"{2 / np.pi * np.sqrt(bent * lam[0] * L):.3f}", f"{time.perf_counter() - t0:.1f}")
        print(" ".join(f"{x:>10s}" for x in row))


def resting(quick):
    print(
        "\n## Resting under gravity: a flat strip (20 x 2 mm, t = 0.2, density 1.2 g/cm^3) clamped over"
        " x < 1 mm at a table edge, hanging under its own weight, vs the heavy elastica (E I = mu w t^3 / 4)"
    )
    from shapely.geometry import box

    from fabkit.lce.field import DirectorField
    from fabkit.shell.predict import Actions

    head = ("mu MPa", "h mm", "tris", "tip drop", "elastica", "linear", "err")
    print(" ".join(f"{x:>9s}" for x in head))
    L, W, t, rho = 20.0, 2.0, 0.2, 1.2
    f = DirectorField(box(0.0, -W / 2, L, W / 2), lambda x, y: 0.0 * x)
    q = 1e-6 * rho * t * W * 9.81  # N/mm
    rows = (
        [(50.0, 0.5), (1.0, 0.5)]
        if quick
        else [(50.0, 0.7), (50.0, 0.5), (50.0, 0.35), (5.0, 0.5), (1.0, 0.5)]
    )
    for mu, h in rows:
        a = Actions(density=rho, pin=(-20.0, 0.0, 21.0))
        # the force tolerance is relative to mu t h: resolve the weight to 0.1 %
        p = predict(f, 1.0, 1.0, t, mu, mesh_size=h, perturbation=1e-6, actions=a, tol=1e-3 * q / (mu * t))
        X, pts = p.result.X, p.mesh.points
        drop = float(X[np.abs(pts[:, 0] - 1.0) < 0.2, 2].mean() - X[np.abs(pts[:, 0] - L) < 0.2, 2].mean())
        EI = 3 * mu * W * t**3 / 12
        e = heavy_elastica_tip(q / EI, L - 1.0)
        lin = q * (L - 1.0) ** 4 / (8 * EI)
        row = (f"{mu:g}", f"{h:g}", str(len(p.mesh.triangles)), f"{drop:.4f}", f"{e:.4f}", f"{lin:.4f}")
        print(" ".join(f"{x:>9s}" for x in row) + f" {drop / e - 1:+9.1%}")


ARMS = ("+x", "-x", "+y", "-y")


def arm_curls(p, centre_r: float = 1.5):
    """Per arm of the actuated 4-arm gripper (+x, -x, +y, -y): the radius of the circle best fitting its
    centre line from 10 mm out to the tip, and the arm's mean height (its part beyond 8 mm from the
    centre) above the centre square (mm: < 0 the arm hangs down, towards a ball under the centre)."""
    P, X = p.mesh.points, p.result.X
    c = X[np.hypot(*P.T) < centre_r].mean(axis=0)
    rows = []
    for ax, sgn in ((0, 1), (0, -1), (1, 1), (1, -1)):
        on = (np.abs(P[:, 1 - ax]) < 1.0) & (sgn * P[:, ax] >= 10.0)
        _, R, _, _ = measure.fit_circle(X[on])
        arm = (np.abs(P[:, 1 - ax]) < 6.0) & (sgn * P[:, ax] >= 8.0)
        rows.append((f"{'+-'[sgn < 0]}{'xy'[ax]}", R, float(X[arm, 2].mean() - c[2])))
    return rows


CLAW_GRADIENT = -0.2  # recipes/lce_gripper.yaml: the ball-side (bottom) face 0.2 more actuated than the top


# (stimulus s, gradient g) of the free-actuation rows; the quick run takes the first. Partial actuation
# with -0.2 leaves the arms on mixed sides; a stronger gradient (a lamp warming one face) takes all four
# down again with a larger curl
FREE = ((1.0, CLAW_GRADIENT), (1.0, 0.0), (0.5, CLAW_GRADIENT), (0.7, -0.5))
# (s, g, ball radius mm) of the holding rows, each pulled frictionless and with mu = 0.5 and 1; the first
# is recipes/lce_gripper.yaml's
HOLD = ((1.0, CLAW_GRADIENT, 5.0), (1.0, CLAW_GRADIENT, 7.5), (1.0, 0.0, 5.0), (0.7, -0.5, 7.5))
HOLD_MESH = 0.8  # mm: the held weight is within 4 % of the 0.6 and 0.5 mm meshes' (--only holding_mesh)
STIMULUS_STEPS = 6  # as the recipe: the arms settle on the ball on the way


def holding(quick):
    print(
        "\n## Holding test (gripper designed for full thermal actuation, t = 0.4, self-contact,"
        f" {HOLD_MESH:g} mm mesh, {STIMULUS_STEPS} stimulus steps, centre held within 1.5 mm, max 400 Newton"
        " iterations per step)"
    )
    h = HOLD_MESH
    print(
        "free actuation (no ball) at stimulus s (simulate.stimulus: stretches 1 + s (lambda - 1)) and"
        " gradient g (simulate.actuation_gradient: top-face stimulus minus bottom's, over the mid's;"
        " the faces take s (1 -+ g/2): above 1 is beyond full actuation)"
    )
    head = f"{'s':>5s} {'g':>5s} {'bottom':>6s} {'converged':>9s} {'CPU s':>6s} "
    print(head + " ".join(f"{a:>14s}" for a in ARMS) + "  same side")
    for s, g in FREE[:1] if quick else FREE:
        p, _, cpu = cpu_timed(_free, g, h, s)
        rows = arm_curls(p)
        arms = " ".join(f"{R:6.2f} / {z:+5.1f}" for _, R, z in rows)
        side = "down" if all(z < 0 for *_, z in rows) else "up" if all(z > 0 for *_, z in rows) else "mixed"
        print(f"{s:5.2f} {g:+5.2f} {s * (1 - g / 2):6.2f} {p.result.success!s:>9s} {cpu:6.1f} {arms}  {side}")
    print("(per arm: curl radius mm / mean height of the arm beyond 8 mm above the centre square mm)")
    print(
        "\nball under the centre square during actuation, then pulled away from the centre until it escapes"
        " (frictionless: 8 steps over 2 R; with friction mu: steps of 0.125 mm until the force has fallen"
        " below half its peak);"
        " curl: the arms' median curl radius on the ball; wrap: how far round the ball from its top the"
        " sheet reaches (within t of it); a frictionless grip needs wrap > 90 deg"
    )
    head = ("s", "g", "ball R mm", "mu", "converged", "curl mm", "wrap deg", "press N", "start N", "peak N")
    head += ("held g", "x own wt", "mu min", "mu for 40x", "states")
    print(" ".join(f"{x:>9s}" for x in head) + f" {'CPU s':>7s}  ramp")
    for s, g, R in HOLD[:1] if quick else HOLD:
        c0 = time.process_time()
        gripped = _gripped(g, R, h, s)
        for mu in (0.0,) if quick else (0.0, 0.5, 1.0):
            row, message = _holding_row(g, R, h, mu, s, gripped)
            print(" ".join(f"{x:>9s}" for x in row) + f" {time.process_time() - c0:7.1f}  {message}")
            c0 = time.process_time()
    print(
        "(start N < 0: the sheet pushes the ball away; press N: the contact forces' magnitudes on the ball"
        " after actuation, summed: a Coulomb friction mu can add at most mu x press to the hold"
        " (the mu > 0 rows simulate it); mu min = cot(wrap): below it no contact's friction can outweigh"
        " the push of its normal force away from the sheet; mu for 40x: the mu the press bound needs for"
        " 40x the sheet's own weight, as the paper's 0.48 g gripper lifts; CPU s: the first row of a"
        " ball includes its actuation)"
    )


GRIPPER_RECIPE = Path(__file__).resolve().parents[1] / "recipes" / "lce_gripper.yaml"
MESHES = (1.2, 1.0, 0.8, 0.6, 0.5)  # simulate.mesh_size of the convergence rows; the quick run takes 1.2, 1.0


def holding_mesh(quick):
    """The shipped gripper recipe's holding test (director + simulate, as `fabkit run` does it) at meshes
    from coarse to fine: what it holds and whether that has converged."""
    print(f"\n## Holding test of recipes/{GRIPPER_RECIPE.name} against the mesh (simulate.mesh_size)")
    _recipe_rows(
        "mesh mm", [(f"{h:g}", [f"simulate.mesh_size={h}"]) for h in (MESHES[:2] if quick else MESHES)]
    )


BALLS = (5.0, 3.0, 2.0)  # ball radii (mm) of --only holding_balls; 5 is the recipe's


def holding_balls(quick):
    """The shipped gripper recipe's holding test with smaller balls, each just under the sheet as the
    recipe's is, pulled up to 3 mm in the recipe's 0.125 mm steps (the 5 mm row is the recipe's run)."""
    print(f"\n## Holding test of recipes/{GRIPPER_RECIPE.name} against the ball radius")
    ramp = ["simulate.ramp.distance=3.0", "simulate.ramp.steps=24"]
    rows = [(f"{R:g}", [f"simulate.obstacles.sphere=[0, 0, {-(R + 0.25)}, {R}]", *ramp]) for R in BALLS]
    _recipe_rows("ball R mm", rows[:1] if quick else rows)


def _recipe_rows(label: str, rows) -> None:
    """One row per (name, overrides) of the shipped gripper recipe run with those overrides."""
    import json
    import tempfile

    from fabkit import api

    head = (label, "triangles", "newton", "energy", "ramp", "peak mm", "held g", "x own wt", "object")
    head += ("wrap deg", "press N", "wall s")
    print(" ".join(f"{x:>9s}" for x in head))
    for name, overrides in rows:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            api.run(GRIPPER_RECIPE, out=tmp, only=["director", "simulate"], overrides=overrides, quiet=True)
            wall = time.perf_counter() - t0
            sim = json.loads((Path(tmp) / "lce_gripper" / "summary.json").read_text())["simulate"]
        hw, lc = sim.get("held_weight", {}), sim.get("load_curve", {})
        row = (name, str(sim["triangles"]), str(sim["newton_iterations"]), f"{sim['energy']:.4f}")
        if not hw:  # the actuated shape did not converge: no ramp
            print(" ".join(f"{x:>9s}" for x in row) + f"  {lc.get('skipped', sim['message'])}")
            continue
        wrap = "none" if hw["wrap_deg"] is None else f"{hw['wrap_deg']:.1f}"
        row += (str(lc["states"]), f"{lc['peak_displacement']:.3f}", f"{hw['held_grams']:.3f}")
        row += (f"{hw['ratio']:.2f}", "held" if hw.get("object_held") else "dropped", wrap)
        row += ("none" if hw["pressing_force"] is None else f"{hw['pressing_force']:.4f}",)
        print(" ".join(f"{x:>9s}" for x in (*row, f"{wall:.1f}")), flush=True)
    print(
        "(ramp: load states until the force fell below simulate.ramp.stop_below of its peak; peak mm: where"
        " the force peaked; held g: the peak force as a weight; object: the recipe's ball at its density;"
        " wrap none: the ball never touched)"
    )


def _free(g: float, h: float, s: float):
    from fabkit.shell.predict import Actions

    a = Actions(self_contact=True, pin=(0, 0, 1.5))
    opts = dict(mesh_size=h, actions=a, max_newton=400, actuation_gradient=g, load_steps=STIMULUS_STEPS)
    return predict(gripper(*THERMAL), *stretches(s), 0.4, 1.0, **opts)


def stretches(s: float) -> tuple[float, float]:
    """The thermal stretches at stimulus s (simulate.stimulus): 1 + s (lambda - 1)."""
    return tuple(1.0 + s * (v - 1.0) for v in THERMAL)


def _gripped(g: float, R: float, h: float, s: float = 1.0):
    """The gripper (designed for full thermal actuation) actuated to stimulus s over a ball of radius R
    under its centre; also the ball's place after actuation and the arms' summed pressing force."""
    from fabkit.shell.experiments import pressing_force
    from fabkit.shell.predict import Actions

    a = Actions(self_contact=True, sphere=(0.0, 0.0, -(R + 0.25), R), pin=(0.0, 0.0, 1.5))
    opts = dict(mesh_size=h, actions=a, max_newton=400, actuation_gradient=g, load_steps=STIMULUS_STEPS)
    p = predict(gripper(*THERMAL), *stretches(s), 0.4, 1.0, **opts)
    ball = p.external.contact.obstacles[0]
    start = type(ball)(ball.centre.copy(), ball.radius)
    return p, start, pressing_force(p.external.contact, p.result.X, ball)


def _pulled(p, s: float, R: float, mu: float):
    """The ball of the gripped state p pulled away from the centre until it escapes (frictionless: 8
    steps over 2 R; with friction mu: as the recipe, 0.125 mm steps until the force has fallen below half
    its peak, which comes within a millimetre). p is copied: one actuated state serves several ramps."""
    import copy

    from fabkit.shell.experiments import Ramp, run_ramp

    p = copy.deepcopy(p)
    distance, steps, stop = (3.0, 24, 0.5) if mu else (2 * R, 8, 0.0)
    ramp = Ramp("sphere", distance, steps, hold=(0.0, 0.0, 1.5), max_newton=400, friction=mu, stop_below=stop)
    return run_ramp(p, *stretches(s), 1.0, ramp, p.external)


def _holding_row(g: float, R: float, h: float, mu: float, s: float = 1.0, gripped=None) -> tuple:
    """One holding test at stimulus s (gripped: _gripped's result for (g, R, h, s), if already made)."""
    from fabkit.shell.contact import node_areas
    from fabkit.shell.experiments import wrap_angle

    p, start, press = gripped or _gripped(g, R, h, s)
    c = _pulled(p, s, R, mu)
    wrap = wrap_angle(p.result.X, start, c.direction, 0.4)
    own = 1.2 * float(node_areas(p.mesh.points, p.mesh.triangles).sum()) * 0.4 * 1e-3  # g
    peak = float(c.force[c.peak])
    held = max(peak, 0.0) / 9.81 * 1e3
    mu40 = 40 * own * 1e-3 * 9.81 / press if press > 0 else float("inf")
    curl = np.median([R for _, R, _ in arm_curls(p)])
    row = (f"{s:g}", f"{g:+g}", f"{R:g}", f"{mu:g}", str(p.result.success), f"{curl:.2f}", f"{wrap:.0f}")
    row += (f"{press:.4f}", f"{c.force[0]:.4f}")
    row += (f"{peak:.4f}", f"{held:.3f}", f"{held / own:.2f}", f"{1 / np.tan(np.radians(wrap)):.2f}")
    return row + (f"{mu40:.2f}", str(len(c.force))), c.message


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="reduced version (a few seconds)")
    ap.add_argument(
        "--only",
        choices=(
            "speed",
            "contact",
            "press",
            "cones",
            "strips",
            "thickness",
            "convergence",
            "gradient",
            "tensile_classes",
            "buckling",
            "resting",
            "holding",
            "holding_mesh",
            "holding_balls",
        ),
    )
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    parts = (speed, contact, press, cones, strips, thickness, convergence, gradient, tensile_classes)
    parts += (buckling, resting, holding, holding_mesh, holding_balls)
    for part in parts:
        if a.only in (None, part.__name__):
            part(a.quick)
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
