#!/usr/bin/python3
"""What the pictures of tools/plots.py must show, asserted on the figures themselves (run by
tests/cli/test_plots.sh on its tiny run):

    /usr/bin/python3 tests/cli/test_plot_content.py RUN_DIR

RUN_DIR holds s0.h5, step-001.h5 and step-002.h5. One line per check; exit 1 if any failed.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import plots  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def axis(fig, gid):
    found = [a for a in fig.axes if a.get_gid() == gid]
    return found[0] if found else None


run = sys.argv[1]
cps = plots.load_all([f"{run}/s0.h5", f"{run}/step-001.h5", f"{run}/step-002.h5"])
last = cps[-1]
deepest_um = last.vertex_depth.max() * 1e6

# profiles: the cut goes through the deepest wear, and the depth axis spans it, magnified.
fig = plots.profiles_figure(cps)
ax = axis(fig, "depth")
check(ax is not None, "profiles: a depth axis of its own")
top = ax.get_ylim()[1]
check(deepest_um <= top <= 1.5 * deepest_um,
      f"profiles: depth axis 0..{top:.3g} um spans the deepest wear {deepest_um:.3g} um, magnified")
drawn = max(np.asarray(c.get_segments())[:, :, 1].max() for c in ax.collections if isinstance(c, LineCollection))
check(drawn >= 0.9 * deepest_um, f"profiles: the drawn depth reaches {drawn:.3g} um of the deepest {deepest_um:.3g} um")
i = int(np.argmax(last.vertex_depth))
x_deep = last.V0[i, 0] * 1e3
check(ax.get_xlim()[0] <= x_deep <= ax.get_xlim()[1], "profiles: the deepest point lies in the drawn range")
fig = plots.profiles_figure(cps, plots.parse_cut("z=1.0"))
check("z = 1 mm" in fig.axes[0].get_title(), "profiles --cut z=1.0: cuts the plane asked for")

# section: by default at a fraction of the bowl radius.
fig = plots.section_figure(cps)
bowl_r_mm = 0.5 * last.case_float("bowl", "diameter_m") * 1e3
r_mm = plots.DEFAULT_RADIUS_FRACTION * bowl_r_mm
check(f"{r_mm:.4g} mm" in fig._suptitle.get_text() and f"{plots.DEFAULT_RADIUS_FRACTION:.3g} of the bowl radius"
      in fig._suptitle.get_text(), f"section: at {r_mm:.4g} mm = {plots.DEFAULT_RADIUS_FRACTION:.3g} of the bowl radius")
try:
    plots.section_figure(cps, radius_fraction=1.0)
    check(False, "section: a radius beyond the blade is refused")
except plots.PlotError as e:
    check("beyond the blade" in str(e), "section: a radius beyond the blade is refused")

# maps: log scale stated, untouched triangles grey (masked), a cumulative depth map.
for scale in ("log", "p99"):
    fig = plots.maps_figure(last, scale)
    n, _ = plots.tri_normals_areas(last.V, last.F)
    face = n[:, 1] > 0.7
    untouched = int((last.tally["contact_time_s"][face] <= 0).sum())
    ax = axis(fig, "pressure|0")
    pc = [c for c in ax.collections if isinstance(c, PolyCollection)][0]
    masked = int(np.ma.getmaskarray(pc.get_array()).sum())
    check(masked == untouched and 0 < untouched < face.sum(),
          f"maps {scale}: {masked} of {face.sum()} triangles of the +y face untouched, drawn masked")
    check(np.allclose(pc.get_cmap().get_bad(), plots.UNTOUCHED_GREY), f"maps {scale}: masked is grey")
    labels = [a.get_ylabel() for a in fig.axes]
    wanted = "log scale" if scale == "log" else "clipped at p99"
    check(sum(wanted in lab for lab in labels) >= 3, f"maps {scale}: the three tally bars say '{wanted}'")
    if scale == "log":
        check(isinstance(pc.norm, LogNorm), "maps log: a logarithmic colour norm")
    else:
        T = last.dt * last.steps_done
        _, area = plots.tri_normals_areas(last.V, last.F)
        on = (face | (n[:, 1] < -0.7)) & (last.tally["contact_time_s"] > 0)
        pressure = last.tally["normal_impulse_N_s"][on] / T / area[on]
        check(np.isclose(pc.norm.vmax, np.percentile(pressure, 99)) and pc.norm.vmax < pressure.max(),
              f"maps p99: pressure colours clipped at the 99th percentile {pc.norm.vmax:.3g} Pa < max {pressure.max():.3g} Pa")
    ax = axis(fig, "cumulative wear depth|1")
    pc = [c for c in ax.collections if isinstance(c, PolyCollection)][0]
    face_m = n[:, 1] < -0.7
    check(ax is not None and np.allclose(pc.get_array(), last.vertex_depth[last.F].mean(axis=1)[face_m] * 1e6),
          f"maps {scale}: a map of the cumulative wear depth [um]")

# lifespan: the power axis from zero with the relative change stated; vertex depth and W_E apart.
fig = plots.lifespan_figure(cps)
ax = axis(fig, "power")
check(ax.get_ylim()[0] <= 0.0 and "%" in ax.get_title(), f"lifespan: power from zero, '{ax.get_title()}'")
labels = axis(fig, "depth").get_legend_handles_labels()[1]
check(any("vertex depth" in lab for lab in labels) and any("W_E" in lab for lab in labels),
      "lifespan: vertex depth and triangle W_E are two named lines")
we = [line for line in axis(fig, "depth").get_lines() if "W_E of the step" in line.get_label()][0]
check(np.isclose(we.get_ydata()[-1], last.last_depth.max() * 1e3), "lifespan: W_E of the last step from its checkpoint")
# lifespan: the bed's turn against the blade's, and the tally's shear power, from the window ends.
flow = [line for line in axis(fig, "flow").get_lines() if "angular speed" in line.get_label()][0]
phi = np.arctan2(last.x[:, 1], last.x[:, 0])
rho = np.hypot(last.x[:, 0], last.x[:, 1])
v_theta = -np.sin(phi) * last.v[:, 0] + np.cos(phi) * last.v[:, 1]
blade_rad_s = float(last.case["blade"]["rpm"]) * np.pi / 30.0
check(np.isclose(flow.get_ydata()[-1], np.mean(v_theta / rho) / blade_rad_s, rtol=1e-9),
      f"lifespan: bed turn / blade turn of the last step ({flow.get_ydata()[-1]:.4f}) from its particles")
shear = axis(fig, "shear").get_lines()[0]
window_s = last.steps_total * last.dt * last.members
check(np.isclose(shear.get_ydata()[-1], last.tally["shear_energy_J"].sum() / window_s * 1e3, rtol=1e-12),
      "lifespan: shear power of the last step from its tally")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
