"""Run by tests/io/test_paraview.sh under pvpython: ParaView's readers on an exported tiny run.

    pvpython paraview_smoke.py OUT_DIR RUN_DIR

Every reader must give, at every time, the checkpoint's particle count, blade vertex and
triangle counts and every field; the .pvd's times are the checkpoints' /run/time_s, and the
shear power summed over the blade equals the tallied energy over the window time.
"""
import os
import sys

import h5py
import numpy as np
from paraview import servermanager
from paraview.simple import PVDReader, Xdmf3ReaderS, XDMFReader

out, run = (os.path.abspath(a) for a in sys.argv[1:3])
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


names = ["step-000", "mid", "step-001"]
cps = {}
for n in names:
    with h5py.File(f"{run}/{n}.h5", "r") as f:
        T = f["/run/dt_s"][()] * f["/run/window_steps_done"][()]
        cps[n] = {"time": float(f["/run/time_s"][()]), "particles": len(f["/particles/x_m"]),
                  "vertices": len(f["/blade/V_m"]), "triangles": len(f["/blade/F"]),
                  "shear": f["/tally/shear_energy_J"][()].sum() / T if T > 0 else 0.0}
order = sorted(names, key=lambda n: cps[n]["time"])
times = [cps[n]["time"] for n in order]
BLADE_CELL = {"shear_power_W", "shear_power_density_W_m2", "slip_power_W", "pressure_Pa",
              "sliding_speed_m_s", "touched", "last_erosion_depth_m", "contact_steps",
              "contacts_started"}
PARTICLE_POINT = {"id", "radius_m", "velocity_m_s", "v_radial_m_s", "v_tangential_m_s",
                  "v_vertical_m_s", "omega_rad_s", "spin_rad_s", "half_extent_a_m",
                  "half_extent_b_m", "half_extent_c_m", "blockiness", "axis_a_m", "axis_b_m",
                  "axis_c_m"}


def shear_sum(reader, t):
    reader.UpdatePipeline(t)
    data = servermanager.Fetch(reader)
    if data.IsA("vtkMultiBlockDataSet"):
        data = data.GetBlock(0)
    a = data.GetCellData().GetArray("shear_power_W")
    return sum(a.GetValue(i) for i in range(a.GetNumberOfTuples())) if a else float("nan")


readers = [("pvd", lambda part: PVDReader(FileName=f"{out}/{part}.pvd")),
           ("xdmf3 (default)", lambda part: Xdmf3ReaderS(FileName=[f"{out}/{part}-series.xdmf"])),
           ("xdmf2", lambda part: XDMFReader(FileNames=[f"{out}/{part}-series.xdmf"]))]
for label, make in readers:
    blade, particles = make("blade"), make("particles")
    check([float(t) for t in blade.TimestepValues] == times and
          [float(t) for t in particles.TimestepValues] == times, f"{label}: times {times}")
    for n, t in zip(order, times):
        c = cps[n]
        particles.UpdatePipeline(t)
        info = particles.GetDataInformation()
        check(info.GetNumberOfPoints() == c["particles"] and info.GetNumberOfCells() == c["particles"],
              f"{label} t={t:.4g}: {info.GetNumberOfPoints()} particles, {info.GetNumberOfCells()} cells "
              f"(checkpoint {c['particles']})")
        got = set(particles.PointData.keys())
        check(PARTICLE_POINT <= got, f"{label} t={t:.4g}: particle fields, missing {sorted(PARTICLE_POINT - got)}")
        blade.UpdatePipeline(t)
        info = blade.GetDataInformation()
        check(info.GetNumberOfPoints() == c["vertices"] and info.GetNumberOfCells() == c["triangles"],
              f"{label} t={t:.4g}: blade {info.GetNumberOfPoints()} vertices, {info.GetNumberOfCells()} triangles")
        got = set(blade.CellData.keys())
        check(BLADE_CELL <= got and "cumulative_wear_depth_m" in blade.PointData.keys(),
              f"{label} t={t:.4g}: blade fields, missing {sorted(BLADE_CELL - got)}")
        s = shear_sum(blade, t)
        check(abs(s - c["shear"]) <= 1e-9 * max(abs(c["shear"]), 1e-300) + 1e-300,
              f"{label} t={t:.4g}: total shear power {s:.6g} W (checkpoint {c['shear']:.6g} W)")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
