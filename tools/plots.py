#!/usr/bin/python3
"""Pictures of wearstep checkpoints (PNG): worn profiles, cross-sections, face maps, flow, lifespan.

Run with Debian's Python, which has h5py, matplotlib and numpy:

    /usr/bin/python3 tools/plots.py profiles run/step-002.h5 run/step-004.h5 run/step-006.h5 \\
        run/step-008.h5 -o profiles.png
    /usr/bin/python3 tools/plots.py section run/step-00[2468].h5 -o section.png
    /usr/bin/python3 tools/plots.py maps run/step-008.h5 -o maps.png
    /usr/bin/python3 tools/plots.py flow run/step-008.h5 -o flow.png
    /usr/bin/python3 tools/plots.py lifespan run/ -o lifespan.png

Every picture has lengths in mm, colour bars with units and a title naming the case (the
`name` key of [case] in /case/text) and the step (/run/step_index). The file layout is the one of
docs/checkpoint.md. On any error (missing file, a file that is not a wearstep checkpoint, a
dataset missing) the script prints one line on stderr and exits 1.
"""

import argparse
import glob
import os
import sys

PROG = "plots.py"
APT_PACKAGES = "python3-h5py python3-matplotlib python3-numpy"

try:
    import numpy as np

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection, LineCollection, PolyCollection
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.cm import ScalarMappable
    from matplotlib.ticker import MaxNLocator

    import h5py
except ImportError as e:  # one line, not a traceback: which Python, which packages
    print(f"{PROG}: error: {sys.executable} cannot import {e.name or e}; run the script with "
          f"Debian's /usr/bin/python3 and install its packages: apt-get install {APT_PACKAGES}",
          file=sys.stderr)
    sys.exit(1)

MM = 1e3  # metres -> millimetres


class PlotError(Exception):
    """An error reported as one line on stderr, exit status 1."""


# --------------------------------------------------------------------------------------------
# Reading checkpoints


def _text(value):
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace").rstrip("\0")
    if isinstance(value, np.ndarray):
        return _text(value[()])
    return str(value)


class Checkpoint:
    """The parts of one checkpoint the pictures need (read eagerly, file closed afterwards)."""

    def __init__(self, path):
        self.path = path
        if not os.path.exists(path):
            raise PlotError(f"{path}: no such file")
        if not os.path.isfile(path):
            raise PlotError(f"{path}: not a regular file")
        try:
            f = h5py.File(path, "r")
        except OSError:
            raise PlotError(f"{path}: not a wearstep checkpoint (not an HDF5 file or truncated)")
        with f:
            fmt = f.attrs.get("format")
            if fmt is None:
                raise PlotError(f"{path}: not a wearstep checkpoint (format attribute missing)")
            if _text(fmt) != "wearstep-checkpoint":
                raise PlotError(f"{path}: not a wearstep checkpoint (format is '{_text(fmt)}')")
            self._f = f
            self.step = int(self._get("/run/step_index"))
            self.case_text = _text(self._get("/case/text"))
            self.V = self._get("/blade/V_m")
            self.V0 = self._get("/blade/V_original_m")
            self.F = self._get("/blade/F").astype(np.int64)
            self.angle = float(self._get("/blade/angle_rad"))
            self.vertex_depth = self._get("/wear/vertex_depth_m")
            self.last_depth = self._get("/wear/last_depth_m")
            self.time_s = float(self._get("/run/time_s"))
            self.tally = {k: self._get("/tally/" + k) for k in
                          ("shear_energy_J", "normal_impulse_N_s", "sliding_distance_m",
                           "contact_time_s")}
            self.dt = float(self._get("/run/dt_s"))
            self.steps_done = int(self._get("/run/window_steps_done"))
            self.steps_total = int(self._get("/run/window_steps_total"))
            # A tally pooled from an ensemble (wearstep erode) sums its members' windows.
            self.members = max(1, int(f["/tally/members"][()])) if "/tally/members" in f else 1
            self.x = self._get("/particles/x_m")
            self.v = self._get("/particles/v_m_s")
            self.r = self._get("/particles/radius_m")
            self.history = {k: self._get("/wear/history/" + k) for k in
                            ("step", "volume_lost_m3", "max_depth_m", "blade_power_W",
                             "volume_m3")}
            del self._f
        self.case = parse_ini(self.case_text)
        self.name = self.case.get("case", {}).get("name", "?")

    @property
    def window_time_s(self):
        """Simulated time the tally covers: the window so far, times the members pooled."""
        return self.dt * max(self.steps_done, 0) * self.members

    def _get(self, name):
        if name not in self._f:
            raise PlotError(f"{self.path}: dataset {name} missing (not a complete wearstep checkpoint)")
        return self._f[name][()]

    def case_float(self, section, key, default=None):
        try:
            return float(self.case[section][key])
        except (KeyError, ValueError):
            if default is None:
                raise PlotError(f"{self.path}: /case/text has no [{section}] {key}")
            return default


def parse_ini(text):
    out, section = {}, ""
    for line in text.splitlines():
        line = line.strip()
        if not line or line[0] in "#;":
            continue
        if line.startswith("[") and line.endswith("]"):
            section = line[1:-1].strip()
            out.setdefault(section, {})
        elif "=" in line:
            k, v = line.split("=", 1)
            out.setdefault(section, {})[k.strip()] = v.split("#")[0].strip()
    return out


def load_all(paths):
    cps = [Checkpoint(p) for p in paths]
    return sorted(cps, key=lambda c: c.step)


# --------------------------------------------------------------------------------------------
# Geometry helpers


def slice_mesh(V, F, axis, value):
    """Segments where the triangles (V, F) cross the plane coordinate[axis] = value.

    Returns an array (k, 2, 3) of segment end points. Vertices on the plane count as lying on
    the positive side, so each crossing is found once (also for edges lying in the plane)."""
    d = V[:, axis] - value
    pos = d[F] >= 0.0  # (T, 3)
    n_pos = pos.sum(axis=1)
    cut = (n_pos == 1) | (n_pos == 2)
    segs = []
    for tri, p in zip(F[cut], pos[cut]):
        pts = []
        for a, b in ((0, 1), (1, 2), (2, 0)):
            if p[a] != p[b]:
                ia, ib = tri[a], tri[b]
                t = d[ia] / (d[ia] - d[ib])
                pts.append(V[ia] + t * (V[ib] - V[ia]))
        if len(pts) == 2:
            segs.append(pts)
    return np.array(segs).reshape(-1, 2, 3)


def tri_normals_areas(V, F):
    c = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    a2 = np.linalg.norm(c, axis=1)
    n = c / np.where(a2 > 0, a2, 1.0)[:, None]
    return n, 0.5 * a2


def step_colours(cps):
    steps = [c.step for c in cps]
    lo, hi = min(steps), max(steps)
    norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1)
    cmap = plt.get_cmap("viridis")
    return norm, cmap, [cmap(norm(s)) for s in steps]


def add_step_colourbar(fig, axes, norm, cmap):
    sm = ScalarMappable(norm=norm, cmap=cmap)
    sm.set_array([])
    cb = fig.colorbar(sm, ax=axes, shrink=0.9)
    cb.set_label("step index [wear windows]")
    cb.locator = MaxNLocator(integer=True)
    cb.update_ticks()


def draw_segments(ax, segs, i, j, colour, style, label, lw=1.6):
    if len(segs) == 0:
        return
    lines = segs[:, :, [i, j]] * MM
    ax.add_collection(LineCollection(lines, colors=[colour], linestyles=style, linewidths=lw,
                                     label=label))


def steps_text(cps):
    return ", ".join(str(c.step) for c in cps)


def save(fig, out):
    try:
        fig.savefig(out, dpi=150)
    except OSError as e:
        raise PlotError(f"{out}: cannot write ({e.strerror or e})")
    plt.close(fig)
    print(f"wrote {out}")


# --------------------------------------------------------------------------------------------
# profiles

AXES = "xyz"
AXIS_TEXT = {0: "x (along the blade)", 1: "y (across the blade)", 2: "z (height)"}


def vertex_normals(V, F):
    n, area = tri_normals_areas(V, F)
    out = np.zeros_like(V)
    for k in range(3):
        np.add.at(out, F[:, k], n * area[:, None])
    return out / np.maximum(np.linalg.norm(out, axis=1), 1e-300)[:, None]


def parse_cut(text):
    """'z=1.1' -> (2, 0.0011): a plane of the blade frame, coordinate in mm."""
    try:
        axis, value = text.split("=", 1)
        return AXES.index(axis.strip().lower()), float(value) / MM
    except ValueError:
        raise PlotError(f"--cut {text!r}: expected AXIS=MM with AXIS x, y or z (e.g. z=1.1)")


def deepest_cut(c):
    """The plane through the deepest worn vertex of `c` that contains its surface normal:
    across the blade's faces a height cut (z = const, an x-y profile), across the top or bottom
    face a cut y = const (an x-z profile)."""
    i = int(np.argmax(c.vertex_depth)) if len(c.vertex_depth) else 0
    if len(c.vertex_depth) == 0 or c.vertex_depth[i] <= 0:
        raise PlotError(f"{c.path}: no wear yet (step {c.step}), so there is no deepest wear to "
                        "cut through; give --cut AXIS=MM")
    normal = vertex_normals(c.V0, c.F)[i]
    axis = 1 if np.argmax(np.abs(normal)) == 2 else 2
    return axis, float(c.V[i, axis]), i


def segment_depths(points, segs):
    """Distance of each 2-D point (k, 2) to the nearest of the 2-D segments (m, 2, 2)."""
    if len(points) == 0 or len(segs) == 0:
        return np.zeros(len(points))
    a, b = segs[None, :, 0, :], segs[None, :, 1, :]
    p = points[:, None, :]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(axis=2) / np.maximum((ab * ab).sum(axis=2), 1e-300), 0.0, 1.0)
    d = np.linalg.norm(p - (a + t[..., None] * ab), axis=2)
    return d.min(axis=1)


def profiles_figure(cps, cut=None):
    """The section of every checkpoint's blade by one plane and, on its own axis, the depth of
    each worn section point below the unworn section (in um). Returns the figure."""
    last = cps[-1]
    if cut is None:
        axis, value, deepest = deepest_cut(last)
        where = (f"through the deepest wear (vertex depth {last.vertex_depth[deepest] * 1e6:.4g} um "
                 f"at x, y, z = " + ", ".join(f"{q * MM:.4g}" for q in last.V0[deepest]) + " mm)")
    else:
        axis, value = cut
        where = "chosen with --cut"
    lo, hi = last.V0[:, axis].min(), last.V0[:, axis].max()
    if not lo < value < hi:
        raise PlotError(f"cut {AXES[axis]} = {value * MM:.4g} mm misses the blade "
                        f"({AXES[axis]} from {lo * MM:.4g} to {hi * MM:.4g} mm)")
    i, j = [k for k in range(3) if k != axis]
    norm, cmap, colours = step_colours(cps)
    fig, (ax_s, ax_d) = plt.subplots(2, 1, figsize=(11, 8.5), constrained_layout=True,
                                     gridspec_kw={"height_ratios": [1, 1.3]})
    unworn = slice_mesh(last.V0, last.F, axis, value)
    unworn2 = unworn[:, :, [i, j]]
    deepest_um = 0.0
    for c, col in zip(cps, colours):
        segs = slice_mesh(c.V, c.F, axis, value)
        draw_segments(ax_s, segs, i, j, col, "solid", f"step {c.step}")
        pts = segs[:, :, [i, j]].reshape(-1, 2)
        depth_um = segment_depths(pts, unworn2) * 1e6
        # Each section segment drawn from its two ends' depths (both faces of a cut overlay).
        lines = np.stack([pts[:, 0] * MM, depth_um], axis=1).reshape(-1, 2, 2)
        ax_d.add_collection(LineCollection(lines, colors=[col], linewidths=1.2, label=f"step {c.step}"))
        deepest_um = max(deepest_um, depth_um.max() if depth_um.size else 0.0)
    draw_segments(ax_s, unworn, i, j, "k", "dashed", "unworn", lw=1.2)
    ax_s.autoscale_view()
    ax_s.set_aspect("equal", adjustable="datalim")
    ax_s.set_xlabel(f"{AXIS_TEXT[i]} [mm]")
    ax_s.set_ylabel(f"{AXIS_TEXT[j]} [mm]")
    ax_s.set_title(f"blade section by the plane {AXES[axis]} = {value * MM:.4g} mm (blade frame), "
                   f"true scale", fontsize=10)
    ax_s.grid(True, alpha=0.3)
    ax_s.legend(loc="upper right", fontsize=8, framealpha=0.7)
    ax_d.set_gid("depth")
    ax_d.set_ylim(0.0, 1.1 * deepest_um if deepest_um > 0 else 1.0)
    ax_d.set_xlim(*ax_s.get_xlim())
    ax_d.set_xlabel(f"{AXIS_TEXT[i]} [mm]")
    ax_d.set_ylabel("depth below the unworn section [um]")
    ax_d.set_title("worn minus unworn: distance of each worn section point to the unworn "
                   "section, magnified", fontsize=10)
    ax_d.grid(True, alpha=0.3)
    ax_d.legend(loc="upper right", fontsize=8, framealpha=0.7)
    add_step_colourbar(fig, [ax_s, ax_d], norm, cmap)
    fig.suptitle(f"case {last.name}: worn profiles {where}, steps {steps_text(cps)}",
                 fontsize=10)
    return fig


def cmd_profiles(args):
    cps = load_all(args.files)
    save(profiles_figure(cps, parse_cut(args.cut) if args.cut else None), args.output)


# --------------------------------------------------------------------------------------------
# section

# The paper's section is at 65 mm of its 67.5 mm bowl radius.
DEFAULT_RADIUS_FRACTION = 65.0 / 67.5


def section_figure(cps, radius_mm=None, radius_fraction=DEFAULT_RADIUS_FRACTION):
    last = cps[-1]
    V0 = last.V0
    half = np.abs(V0[:, 0]).max()
    bowl_r = 0.5 * last.case_float("bowl", "diameter_m")
    if radius_mm is not None:
        radius, said = radius_mm / MM, f"{radius_mm:g} mm"
    else:
        radius = radius_fraction * bowl_r
        said = f"{radius_fraction:.4g} of the bowl radius = {radius * MM:.4g} mm"
    if not radius < half:
        raise PlotError(f"radius {said} is beyond the blade (half-length "
                        f"{half * MM:.4g} mm, {half / bowl_r:.4g} of the bowl radius); give a "
                        f"smaller --radius-fraction or --radius-mm")
    planes = [p for p in (radius, -radius) if V0[:, 0].min() < p < V0[:, 0].max()]
    norm, cmap, colours = step_colours(cps)
    fig, axes = plt.subplots(1, len(planes), figsize=(6 * len(planes) + 1.5, 6),
                             constrained_layout=True, squeeze=False)
    axes = axes[0]
    for ax, xp in zip(axes, planes):
        for c, col in zip(cps, colours):
            draw_segments(ax, slice_mesh(c.V, c.F, 0, xp), 1, 2, col, "solid", f"step {c.step}")
        draw_segments(ax, slice_mesh(V0, last.F, 0, xp), 1, 2, "k", "dashed", "unworn", lw=1.2)
        ax.autoscale_view()
        ax.set_aspect("equal", adjustable="datalim")
        ax.margins(0.08)
        ax.set_xlabel("y (across the blade) [mm]")
        ax.set_ylabel("z (height) [mm]")
        ax.set_title(f"plane x = {xp * MM:+.4g} mm (blade frame)", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center", fontsize=8, framealpha=0.7)
    add_step_colourbar(fig, list(axes), norm, cmap)
    fig.suptitle(f"case {last.name}: blade cross-section at radius {radius * MM:.4g} mm "
                 f"({radius / bowl_r:.3g} of the bowl radius), steps {steps_text(cps)}")
    return fig


def cmd_section(args):
    cps = load_all(args.files)
    save(section_figure(cps, args.radius_mm, args.radius_fraction), args.output)


# --------------------------------------------------------------------------------------------
# maps


UNTOUCHED_GREY = (0.6, 0.6, 0.6, 1.0)


def colour_scale(values, scale):
    """Norm and the words for the colour bar: 'log' from the 1st percentile of the positive
    values to the largest, 'p99' linear from 0 clipped at the 99th percentile, 'linear' 0 to
    the largest."""
    finite = values[np.isfinite(values)]
    top = finite.max() if finite.size and finite.max() > 0 else 1.0
    if scale == "log":
        pos = finite[finite > 0]
        lo = np.percentile(pos, 1) if pos.size else top * 1e-3
        lo = min(lo, top * 0.999)
        return LogNorm(vmin=lo, vmax=top, clip=True), "log scale"
    if scale == "p99":
        cap = np.percentile(finite, 99) if finite.size else top
        cap = cap if cap > 0 else top
        return (Normalize(vmin=0.0, vmax=cap, clip=True),
                f"linear, clipped at p99 = {cap:.3g} (max {top:.3g})")
    return Normalize(vmin=0.0, vmax=top), "linear"


def maps_figure(c, scale="log"):
    n, area = tri_normals_areas(c.V, c.F)
    window_t = c.window_time_s
    t = c.tally
    touched = t["contact_time_s"] > 0
    if window_t <= 0:
        raise PlotError(f"{c.path}: the window has no time steps yet (window_steps_done = 0); "
                        "the tallies are empty, so there is nothing to map")
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(touched, t["sliding_distance_m"] / t["contact_time_s"], np.nan)
        pressure = np.where(touched, t["normal_impulse_N_s"] / window_t / area, np.nan)
        power = np.where(touched, t["shear_energy_J"] / window_t / area, np.nan)
    depth_um = c.vertex_depth[c.F].mean(axis=1) * 1e6  # per triangle: mean of its vertices
    rows = [("relative surface speed", "mean sliding speed [m/s]", speed, scale, True),
            ("pressure", "mean pressure [Pa]", pressure, scale, True),
            ("shear power", "shear power [W/m$^2$]", power, scale, True),
            ("cumulative wear depth", "cumulative vertex wear depth [um]", depth_um,
             "linear" if scale == "linear" else "p99", False)]
    faces = [("+y face (leading for x > 0)", n[:, 1] > 0.7),
             ("-y face (leading for x < 0)", n[:, 1] < -0.7)]
    ratio = np.ptp(c.V0[:, 2]) / max(np.ptp(c.V0[:, 0]), 1e-12)
    row_h = min(max(5.2 * ratio, 0.8), 5.0) + 1.1
    fig, axes = plt.subplots(len(rows), 2, figsize=(13, len(rows) * row_h + 0.7),
                             constrained_layout=True, squeeze=False)
    polys = c.V[:, [0, 2]][c.F] * MM  # (T, 3, 2) in x-z
    on_faces = faces[0][1] | faces[1][1]
    for r, (qname, unit, val, row_scale, tally) in enumerate(rows):
        norm, scale_text = colour_scale(val[on_faces], row_scale)
        cmap = plt.get_cmap("inferno").copy()
        cmap.set_bad(UNTOUCHED_GREY)
        for col, (fname, mask) in enumerate(faces):
            ax = axes[r, col]
            ax.set_gid(f"{qname}|{col}")
            pc = PolyCollection(polys[mask], cmap=cmap, norm=norm, edgecolors="face",
                                linewidths=0.2)
            pc.set_array(np.ma.masked_invalid(val[mask]))
            ax.add_collection(pc)
            ax.autoscale_view()
            ax.set_aspect("equal", adjustable="box")
            ax.set_title(f"{qname}, {fname}", fontsize=10)
            ax.set_xlabel("x (along the blade) [mm]")
            ax.set_ylabel("z [mm]")
        cb = fig.colorbar(pc, ax=list(axes[r]), shrink=0.95,
                          extend="max" if row_scale == "p99" else "neither")
        cb.set_label(f"{unit}\n{scale_text}" + ("; grey: untouched" if tally else ""),
                     fontsize=8)
    fig.suptitle(f"case {c.name}, step {c.step}: tallies of the window on the blade faces "
                 f"(window {window_t:.4g} s; grey: no contact in the window) and the "
                 f"cumulative wear; seen from +y, x to the right", fontsize=10)
    return fig


def cmd_maps(args):
    c = load_all([args.file])[0]
    save(maps_figure(c, args.scale), args.output)


# --------------------------------------------------------------------------------------------
# flow


def circles(ax, xy_mm, r_mm, values, cmap, norm):
    ec = EllipseCollection(2 * r_mm, 2 * r_mm, np.zeros_like(r_mm), units="xy", offsets=xy_mm,
                           offset_transform=ax.transData, cmap=cmap, norm=norm,
                           edgecolors="k", linewidths=0.3)
    ec.set_array(values)
    ax.add_collection(ec)
    return ec


def sym_norm(v):
    m = np.abs(v).max() if v.size else 1.0
    m = m if m > 0 else 1.0
    return Normalize(vmin=-m, vmax=m)


def cmd_flow(args):
    c = load_all([args.file])[0]
    x, v, rad = c.x, c.v, c.r
    d_max = c.case_float("particles", "d_max_m", default=2.0 * rad.max() if rad.size else 1e-3)
    R = 0.5 * c.case_float("bowl", "diameter_m", default=np.hypot(x[:, 0], x[:, 1]).max())
    rho = np.hypot(x[:, 0], x[:, 1])
    safe = np.where(rho > 0, rho, 1.0)
    er = np.stack([x[:, 0] / safe, x[:, 1] / safe], axis=1)
    v_r = (v[:, :2] * er).sum(axis=1)
    v_t = v[:, 1] * er[:, 0] - v[:, 0] * er[:, 1]  # counter-clockwise (blade sense) positive
    v_z = v[:, 2]

    # Vertical plane: through the axis, perpendicular to the blade (default) or y = 0.
    if args.plane == "perp":
        along = np.array([np.cos(c.angle), np.sin(c.angle)])  # blade direction = plane normal
        inplane = np.array([-np.sin(c.angle), np.cos(c.angle)])
        plane_text = (f"vertical plane through the axis perpendicular to the blade "
                      f"(blade at {np.degrees(c.angle) % 360:.1f} deg)")
        hlabel = "horizontal position in the plane [mm]"
    else:
        along = np.array([0.0, 1.0])
        inplane = np.array([1.0, 0.0])
        plane_text = "vertical plane y = 0 (bowl frame)"
        hlabel = "x (bowl frame) [mm]"
    dist = x[:, :2] @ along
    near = np.abs(dist) < d_max
    s = x[:, :2] @ inplane

    # Top layer: per column (square cells of 2 d_max), particles whose top z + r is at or
    # above the column's 90th percentile.
    top = x[:, 2] + rad
    cell = 2.0 * d_max
    ij = np.floor(x[:, :2] / cell).astype(np.int64)
    keys = ij[:, 0] * 1000003 + ij[:, 1]
    in_top = np.zeros(len(rad), dtype=bool)
    for k in np.unique(keys):
        m = keys == k
        in_top[m] = top[m] >= np.percentile(top[m], 90)

    fig = plt.figure(figsize=(14, 9.5), constrained_layout=True)
    gs = fig.add_gridspec(2, 2)
    panels = [("radial velocity", v_r, "coolwarm", sym_norm(v_r[near])),
              ("tangential velocity (blade sense +)", v_t, "viridis", None),
              ("vertical velocity", v_z, "coolwarm", sym_norm(v_z[near]))]
    zmax = (top.max() if top.size else R) * MM
    for i, (title, val, cmap, norm) in enumerate(panels):
        ax = fig.add_subplot(gs[i // 2, i % 2])
        if norm is None:
            sel = val[near]
            norm = Normalize(vmin=min(sel.min(), 0.0) if sel.size else 0.0,
                             vmax=sel.max() if sel.size else 1.0)
        ec = circles(ax, np.stack([s[near], x[near, 2]], axis=1) * MM, rad[near] * MM,
                     val[near], cmap, norm)
        for wall in (-R, R):
            ax.axvline(wall * MM, color="0.3", lw=1.5)
        ax.axhline(0.0, color="0.3", lw=1.5)
        if args.plane == "perp":  # the plane cuts the blade at the axis: its section, grey
            y0, y1 = c.V0[:, 1].min() * MM, c.V0[:, 1].max() * MM
            z0, z1 = c.V0[:, 2].min() * MM, c.V0[:, 2].max() * MM
            ax.fill([y0, y1, y1, y0], [z0, z0, z1, z1], color="0.6", zorder=0, label="blade")
        ax.set_xlim(-R * MM * 1.05, R * MM * 1.05)
        ax.set_ylim(-0.05 * zmax, zmax * 1.08)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(hlabel)
        ax.set_ylabel("z [mm]")
        ax.set_title(f"{title}: {near.sum()} particles within d_max of the plane", fontsize=10)
        cb = fig.colorbar(ec, ax=ax, shrink=0.9)
        cb.set_label(f"{title.split(' (')[0]} [m/s]")

    ax = fig.add_subplot(gs[1, 1])
    sel = v_t[in_top]
    norm = Normalize(vmin=min(sel.min(), 0.0) if sel.size else 0.0,
                     vmax=sel.max() if sel.size else 1.0)
    ec = circles(ax, x[in_top, :2] * MM, rad[in_top] * MM, v_t[in_top], "viridis", norm)
    th = np.linspace(0, 2 * np.pi, 200)
    ax.plot(R * MM * np.cos(th), R * MM * np.sin(th), color="0.3", lw=1.5)
    # Blade outline (bounding rectangle of the unworn blade, rotated to its angle).
    x0, x1 = c.V0[:, 0].min(), c.V0[:, 0].max()
    y0, y1 = c.V0[:, 1].min(), c.V0[:, 1].max()
    rect = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    ca, sa = np.cos(c.angle), np.sin(c.angle)
    rot = rect @ np.array([[ca, sa], [-sa, ca]])
    ax.plot(rot[:, 0] * MM, rot[:, 1] * MM, color="k", lw=1.2, ls="--", label="blade")
    if args.plane == "perp":
        ax.plot([-R * MM * inplane[0], R * MM * inplane[0]],
                [-R * MM * inplane[1], R * MM * inplane[1]], color="r", lw=0.8, ls=":",
                label="plane of the side views")
    else:
        ax.axhline(0.0, color="r", lw=0.8, ls=":", label="plane of the side views")
    ax.set_xlim(-R * MM * 1.05, R * MM * 1.05)
    ax.set_ylim(-R * MM * 1.05, R * MM * 1.05)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (bowl frame) [mm]")
    ax.set_ylabel("y (bowl frame) [mm]")
    ax.set_title(f"top surface ({in_top.sum()} particles): tangential velocity", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    cb = fig.colorbar(ec, ax=ax, shrink=0.9)
    cb.set_label("tangential velocity [m/s]")
    fig.suptitle(f"case {c.name}, step {c.step}: particle velocities; side views in the "
                 f"{plane_text}")
    save(fig, args.output)


# --------------------------------------------------------------------------------------------
# lifespan


def find_checkpoints(items):
    """Checkpoints named on the command line; a directory stands for its *.h5 files (files
    there that are not checkpoints are skipped)."""
    cps = []
    for item in items:
        if os.path.isdir(item):
            found = []
            for p in sorted(glob.glob(os.path.join(item, "*.h5"))):
                try:
                    found.append(Checkpoint(p))
                except PlotError:
                    continue
            if not found:
                raise PlotError(f"{item}: no wearstep checkpoints (*.h5) in this directory")
            cps.extend(found)
        else:
            cps.append(Checkpoint(item))
    return cps


def bed_turn_fraction(c):
    """Mean over the particles of their angular speed about the bowl axis, v_theta / r, as a
    fraction of the blade's (1: the bed turns with the blade as one body)."""
    x, v = c.x, c.v
    r2 = x[:, 0] ** 2 + x[:, 1] ** 2
    keep = r2 > 0.0
    w = (x[keep, 0] * v[keep, 1] - x[keep, 1] * v[keep, 0]) / r2[keep]
    blade = c.case_float("blade", "rpm") * 2.0 * np.pi / 60.0
    return float(w.mean() / blade)


def lifespan_figure(cps):
    last = max(cps, key=lambda c: c.step)
    h = last.history
    if len(h["step"]) == 0:
        raise PlotError(f"{last.path}: no wear history yet (step {last.step}); run at least one "
                        "step")
    step = h["step"]
    lost = h["volume_lost_m3"] * 1e9  # mm^3
    s0 = np.concatenate([[0], step])  # at step 0 nothing is lost yet
    fig, axes = plt.subplots(4, 1, figsize=(8, 12.5), sharex=True, constrained_layout=True)
    ax = axes[0]
    ax.set_gid("volume")
    ax.bar(step, lost, width=0.6, color="C0", alpha=0.45, label="lost in the step")
    ax.plot(s0, np.concatenate([[0.0], np.cumsum(lost)]), "o-", color="C0", label="cumulative")
    ax.set_ylim(bottom=0.0)
    ax.set_ylabel("blade volume lost [mm$^3$]")
    ax.legend(loc="upper left", fontsize=8)
    ax = axes[1]
    ax.set_gid("depth")
    ax.plot(s0, np.concatenate([[0.0], h["max_depth_m"] * MM]), "o-", color="C3",
            label="largest cumulative vertex depth (distance to the unworn surface)")
    # W_E per triangle of each step: in the checkpoints given at window ends (last_depth_m).
    ends = sorted((c for c in cps if c.step in set(step.tolist()) and len(c.last_depth)
                   and c.steps_done == c.steps_total), key=lambda c: c.step)
    if ends:
        ax.plot([c.step for c in ends], [c.last_depth.max() * MM for c in ends], "s--",
                color="C1", label="largest triangle wear depth W_E of the step")
    target = last.case_float("wear", "target_depth_m", default=0.0)
    if target > 0:
        ax.axhline(target * MM, color="0.4", ls=":", lw=1.0,
                   label=f"wear.target_depth_m = {target * MM:.3g} mm (largest W_E of the "
                         "calibrating window)")
    ax.set_ylim(0.0, 1.35 * ax.get_ylim()[1])  # room for the legend above the lines
    ax.set_ylabel("wear depth [mm]")
    ax.legend(loc="upper left", fontsize=7)
    ax = axes[2]
    ax.set_gid("power")
    p = h["blade_power_W"]
    scale, unit = (1.0, "W")
    pm = np.abs(p).max() if p.size else 0.0
    if 0 < pm < 1e-3:
        scale, unit = (1e6, "µW")
    elif 0 < pm < 1.0:
        scale, unit = (1e3, "mW")
    ax.plot(step, p * scale, "o-", color="C2")
    ax.set_ylim(bottom=min(0.0, (p * scale).min() * 1.1 if p.size else 0.0))
    ax.set_ylim(top=max(ax.get_ylim()[1], (p * scale).max() * 1.1 if p.size else 1.0))
    change = (p[-1] - p[0]) / abs(p[0]) * 100.0 if p.size > 1 and p[0] != 0 else None
    ax.set_title("window-mean blade power; axis from zero" +
                 (f"; change first to last window: {change:+.3g}%" if change is not None else ""),
                 fontsize=9)
    ax.set_ylabel(f"blade power (window mean) [{unit}]")
    # How the bed moves: a bed that turns with the blade as one body rubs the blade little, so
    # the shear tally (what wears it) can fall while the blade's power stays.
    ax = axes[3]
    ax.set_gid("flow")
    if ends:
        st = [c.step for c in ends]
        ax.plot(st, [bed_turn_fraction(c) for c in ends], "o-", color="C4",
                label="bed's mean angular speed / blade's (at the window's end)")
        ax.set_ylim(0.0, 1.15)
        ax.set_ylabel("bed turn / blade turn [-]")
        ax.legend(loc="lower left", fontsize=7)
        tw = ax.twinx()
        tw.set_gid("shear")
        tw.plot(st, [c.tally["shear_energy_J"].sum() / c.window_time_s * 1e3 for c in ends], "^:",
                color="C5", label="blade shear power, window tally")
        tw.set_ylim(bottom=0.0, top=1.15 * tw.get_ylim()[1])
        tw.set_ylabel("blade shear power (tally) [mW]")
        tw.legend(loc="lower right", fontsize=7)
    else:
        ax.text(0.5, 0.5, "no checkpoint at a window's end given", ha="center", va="center",
                transform=ax.transAxes)
    ax.set_xlabel("step index [wear windows]")
    for a in axes:
        a.grid(True, alpha=0.3)
    if len(s0) <= 21:
        ax.set_xticks(s0)
    fig.suptitle(f"case {last.name}: lifespan summary, steps {int(step[0])}..{int(step[-1])} "
                 f"(history of step {last.step})")
    return fig


def cmd_lifespan(args):
    save(lifespan_figure(find_checkpoints(args.inputs)), args.output)


# --------------------------------------------------------------------------------------------


def build_parser():
    p = argparse.ArgumentParser(
        prog=PROG,
        description=__doc__.split("\n\n", 1)[0],
        epilog=__doc__.split("\n\n", 1)[1] + "\nSee `plots.py COMMAND --help` for each "
               "picture. For 25/50/75/100% of an eight-step lifespan pass steps 2, 4, 6, 8.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    def out(sp):
        sp.add_argument("-o", "--output", required=True, metavar="OUT.png",
                        help="PNG file to write")

    sp = sub.add_parser("profiles", help="worn profiles through the deepest wear, depth magnified",
                        description="The blade of each checkpoint cut by one plane of the blade "
                        "frame, by default the plane through the deepest worn vertex of the last "
                        "checkpoint that contains its surface normal (z = const across the large "
                        "faces, y = const across the top), the unworn blade dashed; below it, on "
                        "its own magnified axis, the depth of every worn section point below the "
                        "unworn section [um]. For the paper's 25/50/75/100%% of a lifespan pass "
                        "those four checkpoints.")
    sp.add_argument("files", nargs="+", metavar="STEP.h5")
    sp.add_argument("--cut", metavar="AXIS=MM",
                    help="cut by this plane instead, e.g. z=1.1 (blade frame, mm)")
    out(sp)
    sp.set_defaults(func=cmd_profiles)

    sp = sub.add_parser("section", help="blade cross-section at a radius, steps overlaid",
                        description="Cross-section of the blade (y-z, mm) cut by the plane "
                        "x = radius and x = -radius (blade frame), all checkpoints overlaid, "
                        "the unworn blade dashed. A radius beyond the blade is an error.")
    sp.add_argument("files", nargs="+", metavar="STEP.h5")
    sp.add_argument("--radius-fraction", type=float, default=DEFAULT_RADIUS_FRACTION, metavar="F",
                    help="radius of the cut as a fraction of the bowl radius (default "
                         f"{DEFAULT_RADIUS_FRACTION:.4g}: the paper's 65 mm of 67.5 mm)")
    sp.add_argument("--radius-mm", type=float, default=None, metavar="R",
                    help="radius of the cut in mm (instead of --radius-fraction)")
    out(sp)
    sp.set_defaults(func=cmd_section)

    sp = sub.add_parser("maps", help="face maps of sliding speed, pressure, shear power",
                        description="Maps on the two large blade faces (normal +y and -y, drawn "
                        "in x-z) of the window's tallies: mean sliding speed = sliding_distance / "
                        "contact_time [m/s], pressure = normal_impulse / window time / area [Pa] "
                        "and shear power = shear_energy / window time / area [W/m^2], window "
                        "time = dt * window_steps_done, triangles without contact in the window "
                        "grey; and the cumulative wear depth (mean of each triangle's vertex "
                        "depths) [um]. Colour scales are stated on each bar.")
    sp.add_argument("file", metavar="STEP.h5")
    sp.add_argument("--scale", choices=("log", "p99", "linear"), default="log",
                    help="colour scale of the tallies: log (default; from the 1st percentile "
                         "of the positive values), p99 (linear, clipped at the 99th percentile) "
                         "or linear; the depth map is linear, clipped at its 99th percentile "
                         "unless linear")
    out(sp)
    sp.set_defaults(func=cmd_maps)

    sp = sub.add_parser("flow", help="particle velocities in a vertical plane and on top",
                        description="Particles within d_max of a vertical plane through the bowl "
                        "axis (x-z views, true particle size) coloured by radial, tangential and "
                        "vertical velocity, and the top layer of the bed (per column, z + r at or "
                        "above the 90th percentile) seen from above, coloured by tangential "
                        "velocity (counter-clockwise, the blade's sense, positive).")
    sp.add_argument("file", metavar="STEP.h5")
    sp.add_argument("--plane", choices=("perp", "y0"), default="perp",
                    help="perp: the plane perpendicular to the blade (default); y0: the plane "
                         "y = 0 of the bowl frame")
    out(sp)
    sp.set_defaults(func=cmd_flow)

    sp = sub.add_parser("lifespan", help="volume lost, largest depth, blade power, bed turn per step",
                        description="Per-step volume lost (and cumulative), the largest "
                        "cumulative vertex depth (and the largest triangle wear depth W_E of each "
                        "step, from the window-end checkpoints given) and window-mean blade power "
                        "(axis from zero, relative change stated) from /wear/history of the "
                        "latest checkpoint given (it holds the whole history); below them the "
                        "bed's mean angular speed as a fraction of the blade's and the blade "
                        "shear power of each window's tally, from the window-end checkpoints "
                        "(a bed that turns with the blade as one body wears it little). A "
                        "directory stands for its *.h5 checkpoints.")
    sp.add_argument("inputs", nargs="+", metavar="DIR_OR_FILE")
    out(sp)
    sp.set_defaults(func=cmd_lifespan)
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except PlotError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # anything unexpected still ends as one line
        print(f"{PROG}: error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
