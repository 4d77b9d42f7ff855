#!/usr/bin/python3
"""The exports read by the readers users have: VTK (the `vtk` Python module; on Debian 12 from
python3-paraview, which conflicts with python3-vtk9) reads every .vtp and the .pvd's files, meshio reads every .xdmf (and the temporal collection); counts and values equal
the checkpoint's to float precision, recomputed here from the HDF5 file with h5py. The frame
check: the exported blade and particles overlap no more than the checkpoint's own contacts
(the blade-frame blade drawn with bowl-frame particles, the old XDMF bug, must fail it).

    /usr/bin/python3 tests/io/test_export_readers.py path/to/wearstep

Prints one line per check and exits 1 if any failed.
"""

import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def same(a, b, rtol=1e-12):
    """Equal to float precision: relative to the largest magnitude of the array."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False
    scale = max(np.abs(b).max() if b.size else 0.0, 1e-300)
    return bool(np.all(np.abs(a - b) <= rtol * scale))


def wearstep(*args):
    r = subprocess.run([BIN, *args, "--threads", "1", "--quiet"], capture_output=True, text=True)
    if r.returncode != 0:
        print(f"FAIL wearstep {' '.join(args)}: {r.stdout}{r.stderr}")
        sys.exit(1)


def expected_fields(path):
    """The export's fields from their definitions (docs/export.md), from the checkpoint."""
    with h5py.File(path, "r") as f:
        g = {k: f[k][()] for k in ("/blade/V_m", "/blade/F", "/blade/angle_rad", "/run/dt_s",
                                   "/run/window_steps_done", "/run/time_s", "/run/step_index",
                                   "/particles/x_m", "/particles/v_m_s", "/particles/radius_m",
                                   "/particles/id", "/particles/omega_rad_s", "/wear/vertex_depth_m",
                                   "/wear/last_depth_m")}
        t = {k: f["/tally/" + k][()] for k in f["/tally"] if k != "blocks_done"}
    V, F, a = g["/blade/V_m"], g["/blade/F"].astype(np.int64), float(g["/blade/angle_rad"])
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    T = g["/run/dt_s"] * g["/run/window_steps_done"]
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    touched = t["contact_time_s"] > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        cell = {
            "shear_power_W": t["shear_energy_J"] / T if T > 0 else 0 * area,
            "shear_power_density_W_m2": t["shear_energy_J"] / T / area if T > 0 else 0 * area,
            "slip_power_W": t["slip_energy_J"] / T if T > 0 else 0 * area,
            "pressure_Pa": t["normal_impulse_N_s"] / T / area if T > 0 else 0 * area,
            "sliding_speed_m_s": np.where(touched, t["sliding_distance_m"] / t["contact_time_s"], 0.0),
            "touched": touched.astype(float),
            "last_erosion_depth_m": g["/wear/last_depth_m"],
            "contact_steps": t["contact_steps"],
            "contacts_started": t["contacts_started"],
        }
    x, v = g["/particles/x_m"], g["/particles/v_m_s"]
    rho = np.hypot(x[:, 0], x[:, 1])
    er = np.stack([x[:, 0] / rho, x[:, 1] / rho, 0 * rho], axis=1)
    et = np.stack([-er[:, 1], er[:, 0], 0 * rho], axis=1)
    particles = {"id": g["/particles/id"], "radius_m": g["/particles/radius_m"], "velocity_m_s": v,
                 "v_radial_m_s": (v * er).sum(axis=1), "v_tangential_m_s": (v * et).sum(axis=1),
                 "v_vertical_m_s": v[:, 2], "omega_rad_s": g["/particles/omega_rad_s"],
                 "spin_rad_s": np.linalg.norm(g["/particles/omega_rad_s"], axis=1)}
    return {"V_bowl": V @ Rz.T, "V_blade": V, "F": F, "Rz": Rz, "cell": cell,
            "point": {"cumulative_wear_depth_m": g["/wear/vertex_depth_m"]}, "x": x,
            "particles": particles, "time_s": float(g["/run/time_s"]),
            "step_index": int(g["/run/step_index"]), "touched": touched}


def read_vtp(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    o = r.GetOutput()
    arrays = lambda d: {d.GetArrayName(i): vtk_to_numpy(d.GetArray(i)) for i in range(d.GetNumberOfArrays())}
    cells = vtk_to_numpy(o.GetPolys().GetConnectivityArray()) if o.GetNumberOfPolys() else None
    return {"points": vtk_to_numpy(o.GetPoints().GetData()) if o.GetPoints() else np.zeros((0, 3)),
            "polys": cells, "verts": o.GetNumberOfVerts(), "point": arrays(o.GetPointData()),
            "cell": arrays(o.GetCellData()), "field": arrays(o.GetFieldData())}


# ---------------------------------------------------------------------------------------------
# Frame check geometry: signed distance of points to a closed triangle mesh.


def point_triangle_distance(P, A, B, C):
    """Distance of every point P (n, 3) to every triangle (m): (n, m)."""
    P = P[:, None, :]
    n = np.cross(B - A, C - A)
    n = n / np.linalg.norm(n, axis=1)[:, None]
    h = ((P - A) * n).sum(axis=2)
    Q = P - h[..., None] * n  # projection on the plane
    inside = np.ones(h.shape, dtype=bool)
    for U, W in ((A, B), (B, C), (C, A)):
        inside &= (np.cross(W - U, Q - U) * n).sum(axis=2) >= 0
    best = np.where(inside, np.abs(h), np.inf)
    for U, W in ((A, B), (B, C), (C, A)):
        d = W - U
        s = np.clip(((P - U) * d).sum(axis=2) / (d * d).sum(axis=1), 0, 1)
        best = np.minimum(best, np.linalg.norm(P - (U + s[..., None] * d), axis=2))
    return best.min(axis=1)


def winding_number(P, A, B, C):
    a, b, c = A[None] - P[:, None], B[None] - P[:, None], C[None] - P[:, None]
    la, lb, lc = (np.linalg.norm(q, axis=2) for q in (a, b, c))
    num = (a * np.cross(b, c)).sum(axis=2)
    den = la * lb * lc + (a * b).sum(axis=2) * lc + (a * c).sum(axis=2) * lb + (b * c).sum(axis=2) * la
    return (2 * np.arctan2(num, den)).sum(axis=1) / (4 * np.pi)


def deepest_overlap(x, r, V, F):
    """Largest r - (signed distance of a particle centre to the blade surface), m."""
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    d = point_triangle_distance(x, A, B, C)
    inside = np.abs(winding_number(x, A, B, C)) > 0.5
    return float((r + np.where(inside, d, -d)).max())


# ---------------------------------------------------------------------------------------------


def main():
    with tempfile.TemporaryDirectory(prefix="wearstep-readers-") as tmp:
        return checks(tmp)


def checks(tmp):
    run = os.path.join(tmp, "run")
    os.makedirs(run)
    wearstep("init", os.path.join(ROOT, "tests/cases/tiny.ini"), "-o", f"{run}/step-000.h5")
    wearstep("step", f"{run}/step-000.h5", "-o", f"{run}/mid.h5", "--until", "0.5")
    wearstep("step", f"{run}/step-000.h5", "-o", f"{run}/step-001.h5")
    out, out_blade = os.path.join(tmp, "out"), os.path.join(tmp, "out-blade")
    wearstep("export", run, "-o", out, "--format", "all")
    wearstep("export", run, "-o", out_blade, "--frame", "blade")
    names = ["step-000", "mid", "step-001"]

    # VTK: the .vtp files, and the .pvd collections over them.
    vtps = {}
    for name in names:
        e = expected_fields(f"{run}/{name}.h5")
        b = read_vtp(f"{out}/{name}-blade.vtp")
        p = read_vtp(f"{out}/{name}-particles.vtp")
        vtps[name] = (b, p)
        check(b["points"].shape == e["V_bowl"].shape and same(b["points"], e["V_bowl"]),
              f"vtk {name}-blade.vtp: {len(b['points'])} vertices in the bowl frame")
        check(b["polys"] is not None and np.array_equal(b["polys"].reshape(-1, 3), e["F"]),
              f"vtk {name}-blade.vtp: {len(e['F'])} triangles")
        for k, want in list(e["cell"].items()) + list(e["point"].items()):
            got = b["cell"].get(k, b["point"].get(k))
            check(got is not None and same(got, want), f"vtk {name}-blade.vtp: {k}")
        check(same(b["field"]["time_s"], [e["time_s"]]) and int(b["field"]["step_index"][0]) == e["step_index"],
              f"vtk {name}-blade.vtp: field data time_s, step_index")
        check(same(p["points"], e["x"]) and p["verts"] == len(e["x"]),
              f"vtk {name}-particles.vtp: {len(e['x'])} particles as {p['verts']} vertex cells")
        for k, want in e["particles"].items():
            check(k in p["point"] and same(p["point"][k], want), f"vtk {name}-particles.vtp: {k}")
        some = 0 < e["touched"].sum() < len(e["F"]) if name != "step-000" else True  # init tallies nothing
        check(bool(np.all(b["cell"]["sliding_speed_m_s"][~e["touched"]] == 0)) and some,
              f"vtk {name}-blade.vtp: untouched triangles ({(~e['touched']).sum()}) have sliding speed 0, touched flag 0")
        bb = read_vtp(f"{out_blade}/{name}-blade.vtp")
        pb = read_vtp(f"{out_blade}/{name}-particles.vtp")
        check(same(bb["points"], e["V_blade"]) and same(pb["points"], e["x"] @ e["Rz"]),
              f"vtk {name}, --frame blade: blade as stored, particles turned by -angle")
    for part in ("blade", "particles"):
        root = ET.parse(f"{out}/{part}.pvd").getroot()
        ds = root.findall("./Collection/DataSet")
        times = [float(d.get("timestep")) for d in ds]
        want = sorted((expected_fields(f"{run}/{n}.h5")["time_s"], n) for n in names)
        check([d.get("file") for d in ds] == [f"{n}-{part}.vtp" for _, n in want] and
              times == [t for t, _ in want], f"pvd {part}.pvd: {len(ds)} files in time order with their times")
        check(all(os.path.isfile(os.path.join(out, d.get("file"))) for d in ds), f"pvd {part}.pvd: every file exists")

    # meshio: each per-checkpoint XDMF, and the temporal collections.
    for name in names:
        e = expected_fields(f"{run}/{name}.h5")
        m = meshio.read(f"{out}/{name}-blade.xdmf")
        check(same(m.points, e["V_bowl"]) and len(m.cells) == 1 and m.cells[0].type == "triangle" and
              np.array_equal(m.cells[0].data, e["F"]), f"meshio {name}-blade.xdmf: vertices and triangles")
        for k, want in e["cell"].items():
            check(k in m.cell_data and same(m.cell_data[k][0].ravel(), want), f"meshio {name}-blade.xdmf: {k}")
        check(same(m.point_data["cumulative_wear_depth_m"].ravel(), e["point"]["cumulative_wear_depth_m"]),
              f"meshio {name}-blade.xdmf: cumulative_wear_depth_m")
        m = meshio.read(f"{out}/{name}-particles.xdmf")
        check(same(m.points, e["x"]) and m.cells[0].type == "vertex" and len(m.cells[0].data) == len(e["x"]),
              f"meshio {name}-particles.xdmf: {len(m.points)} particles as vertex cells")
        for k, want in e["particles"].items():
            got = m.point_data.get(k)
            check(got is not None and same(got.reshape(np.shape(want)), want), f"meshio {name}-particles.xdmf: {k}")
    with meshio.xdmf.TimeSeriesReader(f"{out}/blade-series.xdmf") as rd:
        rd.read_points_cells()
        steps = [rd.read_data(k) for k in range(rd.num_steps)]
    want = sorted((expected_fields(f"{run}/{n}.h5")["time_s"], n) for n in names)
    check([s[0] for s in steps] == [t for t, _ in want], "meshio blade-series.xdmf: the times in order")
    check(all(same(s[2]["shear_power_W"][0].ravel(), expected_fields(f"{run}/{n}.h5")["cell"]["shear_power_W"])
              for s, (_, n) in zip(steps, want)), "meshio blade-series.xdmf: shear_power_W of every step")

    # The frame check, on the mid-window checkpoint (the blade turned, particles in contact).
    for name in names:
        e = expected_fields(f"{run}/{name}.h5")
        r = e["particles"]["radius_m"]
        contact = deepest_overlap(e["x"] @ e["Rz"], r, e["V_blade"], e["F"])  # the simulation's own frame
        b, p = vtps[name]
        exported = deepest_overlap(p["points"], r, b["points"], e["F"])
        wrong = deepest_overlap(p["points"], r, read_vtp(f"{out_blade}/{name}-blade.vtp")["points"], e["F"])
        tol = 1e-9
        check(contact < 0.05 * r.min(), f"frame {name}: the checkpoint's deepest blade overlap "
              f"{contact * 1e6:.3g} um is a contact overlap (< 5% of a radius)")
        check(exported <= max(contact, 0.0) + tol, f"frame {name}: exported blade and particles overlap "
              f"by at most {exported * 1e6:.3g} um (contacts: {contact * 1e6:.3g} um)")
        if name == "mid":
            check(wrong > max(contact, 0.0) + 0.1 * r.min(), f"frame {name}: the blade-frame blade with "
                  f"bowl-frame particles overlaps by {wrong * 1e6:.3g} um, so the check can fail")

    print(f"{len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: test_export_readers.py path/to/wearstep", file=sys.stderr)
        sys.exit(2)
    BIN = os.path.abspath(sys.argv[1])
    sys.exit(main())
