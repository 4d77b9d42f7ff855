#!/usr/bin/python3
"""Mesh refinement of the worn blade: does the wear after one window change when the blade mesh
is refined, or only by as much as the seed changes it?

Run with Debian's Python (h5py, numpy):

    /usr/bin/python3 tools/refine.py flows  [--dir checkpoints/refine-mini]   (the long part)
    /usr/bin/python3 tools/refine.py report [--dir checkpoints/refine-mini] [--results FILE]

`flows` makes, for each blade edge length of the ladder (1, 0.5, 0.25 mm), a settled start of
cases/mini.ini at that mesh and flows members `fork --seed k` of one 2-revolution window from it
(`study.py noise`, which also reports the tally's noise against the member count): 4 members on
the coarser meshes, 8 on the finest, whose second half gives the seed noise floor. It is
resumable. `report` erodes pools of 1, 2 and 4 members under each wear setting (a `fork` of each
member with the setting, then `wearstep erode`; the coefficient calibrated on the window, as a
user's first window is) and measures, with `wearstep diff` (CGAL), the Hausdorff distance of the
worn blade between successive refinements and, on the finest mesh, between two pools of other
seeds (the floor). Converged: the last refinement step is within the floor. It also reports the
calibrated coefficient, the largest W_E, the largest node motion and the wall time of erode
(erosion, CGAL validation and writing) at each mesh size. Results go to results.json and
table.md in the folder.
"""

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import study  # noqa: E402  (the same wearstep runner and inspect)

EDGES_UM = [1000, 500, 250]
MEMBERS = {1000: 4, 500: 8, 250: 8}
POOLS = [1, 2, 4]
R_P = 0.00075  # mini's particle radius (d 1.45-1.55 mm)
# (name, label, case keys): the coefficient calibrated on the window (target depth at the field's
# max or percentile), as a user's first window is, under the paper's law and the per-area law,
# smoothed or not; then the coefficient fixed on every mesh ("from:VARIANT": the value VARIANT
# calibrated on the middle mesh with one member), as a literature coefficient is.
VARIANTS = [
    ("paper", "per triangle, calibrated on the max", {}),
    ("area", "per area, calibrated on the max", {"wear.law": "per_area"}),
    ("area-smooth", "per area, smoothed over r_p, calibrated on the max",
     {"wear.law": "per_area", "wear.smoothing_length_m": R_P}),
    ("area-smooth2", "per area, smoothed over 2 r_p, calibrated on the max",
     {"wear.law": "per_area", "wear.smoothing_length_m": 2 * R_P}),
    ("area-smooth2-p99", "per area, smoothed over 2 r_p, calibrated on the 99th percentile",
     {"wear.law": "per_area", "wear.smoothing_length_m": 2 * R_P, "wear.calibration": "percentile",
      "wear.calibration_percentile": 99}),
    ("paper-fixed", "per triangle, alpha fixed", {"wear.alpha_m_per_W": "from:paper"}),
    ("area-fixed", "per area, alpha_A fixed", {"wear.law": "per_area", "wear.alpha_m3_per_W": "from:area"}),
    ("area-fixed-smooth", "per area, alpha_A fixed, smoothed over r_p",
     {"wear.law": "per_area", "wear.alpha_m3_per_W": "from:area", "wear.smoothing_length_m": R_P}),
    ("area-fixed-smooth2", "per area, alpha_A fixed, smoothed over 2 r_p",
     {"wear.law": "per_area", "wear.alpha_m3_per_W": "from:area", "wear.smoothing_length_m": 2 * R_P}),
]
VARIANT = {v[0]: v for v in VARIANTS}


def level_dir(d, edge_um):
    return os.path.join(d, "edge%dum" % edge_um)


def cmd_flows(args):
    for edge in EDGES_UM:
        ld = level_dir(args.dir, edge)
        cmd = [sys.executable, os.path.join(ROOT, "tools", "study.py"), "noise", "--plan", "mini",
               "--members", str(MEMBERS[edge]), "--dir", ld, "--threads", args.threads]
        if edge != 500:  # cases/mini.ini's own mesh is 0.5 mm
            cmd += ["--init-set", "blade.edge_length_m=%g" % (edge * 1e-6)]
        study.log("level %d um: %s" % (edge, " ".join(cmd[2:])))
        if subprocess.run(cmd).returncode != 0:
            sys.exit("refine: the flows of the %d um mesh failed" % edge)


def pooled(d, edge, variant, members):
    """Erode of members (1-based indices) forked with the variant's settings; cached."""
    ld = level_dir(d, edge)
    name, _, variant_settings = variant
    # The paper's law at the paper's 0.25 mm unless the variant says otherwise, as the committed
    # study was made (the case files' own wear settings moved later).
    settings = dict(study.PINNED)
    settings.update(variant_settings)
    for key, x in settings.items():
        if isinstance(x, str) and x.startswith("from:"):
            src = pooled(d, 500, VARIANT[x[5:]], [1])
            if src is None:
                return None
            w = study.inspect(src)["wear"]
            settings[key] = repr(w["alpha_m3_per_W"] if key == "wear.alpha_m3_per_W" else w["alpha_m_per_W"])
    tag = "-".join(str(k) for k in members)
    out = os.path.join(ld, "pool-%s-m%s.h5" % (name, tag))
    if os.path.exists(out):
        return out
    forks = []
    for k in members:
        src = os.path.join(ld, "m%d.h5" % k)
        if not os.path.exists(src):
            sys.exit("refine: %s missing: run `refine.py flows` first" % src)
        dst = os.path.join(ld, "v-%s-m%d.h5" % (name, k))
        if not os.path.exists(dst):
            study.wearstep("fork", src, "-o", dst, *study.sets(settings), "--force", capture=True)
        forks.append(dst)
    fail = out[:-3] + ".refused"
    if os.path.exists(fail):
        return None
    r = subprocess.run([study.WEARSTEP, "erode", *forks, "-o", out, "--threads", args_threads, "--quiet", "--force"],
                       capture_output=True, text=True)
    if r.returncode != 0:  # an erosion the mesh cannot take is a result too
        with open(fail, "w") as f:
            f.write(r.stderr.strip().splitlines()[-1] + "\n")
        return None
    return out


def refusal(d, edge, variant, members):
    tag = "-".join(str(k) for k in members)
    path = os.path.join(level_dir(d, edge), "pool-%s-m%s.refused" % (variant[0], tag))
    with open(path) as f:
        return f.read().strip()


def hausdorff_um(a, b):
    diff = json.loads(study.wearstep("diff", "--json", a, b, capture=True, ok=(0, 1)))
    return diff["blade"]["hausdorff_m"] * 1e6


args_threads = "1"


def cmd_report(args):
    global args_threads
    args_threads = args.threads
    res = {"case": "cases/mini.ini", "edges_um": EDGES_UM, "pools": POOLS, "variants": [], "date_utc":
           time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    for v in VARIANTS:
        row = {"name": v[0], "label": v[1], "settings": {k: str(x) for k, x in v[2].items()}, "pools": {}}
        for n in POOLS:
            first = list(range(1, n + 1))
            files = {e: pooled(args.dir, e, v, first) for e in EDGES_UM}
            finest = EDGES_UM[-1]
            other = pooled(args.dir, finest, v, list(range(n + 1, 2 * n + 1)))
            refused = {str(e): refusal(args.dir, e, v, first) for e in EDGES_UM if files[e] is None}
            if other is None:
                refused["floor"] = refusal(args.dir, finest, v, list(range(n + 1, 2 * n + 1)))
            if refused:
                row["pools"][str(n)] = {"refused": refused}
                study.log("%-18s %d member(s): erosion refused: %s" % (v[0], n, refused))
                continue
            steps = [hausdorff_um(files[EDGES_UM[i]], files[EDGES_UM[i + 1]]) for i in range(len(EDGES_UM) - 1)]
            floor = hausdorff_um(files[finest], other)
            per_mesh = {}
            for e in EDGES_UM:
                info = study.inspect(files[e])
                w = info["wear"]
                per_mesh[str(e)] = {
                    "alpha": w["alpha_m3_per_W"] if w["law"] == "per_area" else w["alpha_m_per_W"],
                    "max_wear_m": w["last_max_wear_m"], "max_node_motion_m": w["last_max_node_motion_m"],
                    "calibration_relative_error": w["calibration_relative_error"],
                    "erode_wall_s": info["provenance"]["wall_time_s"],
                    "triangles": info["blade"]["triangles"] if "triangles" in info["blade"] else None}
            row["pools"][str(n)] = {"refinement_hausdorff_um": steps, "floor_hausdorff_um": floor,
                                    "converged": bool(steps[-1] <= floor), "per_mesh": per_mesh}
            study.log("%-18s %d member(s): refinement steps %s um, floor %.1f um" % (
                v[0], n, ", ".join("%.1f" % x for x in steps), floor))
        res["variants"].append(row)
    with open(args.results or os.path.join(args.dir, "results.json"), "w") as f:
        json.dump(res, f, indent=1)
    write_table(res, os.path.join(args.dir, "table.md"))
    study.log("wrote %s and table.md" % (args.results or os.path.join(args.dir, "results.json")))


def write_table(res, path):
    e = res["edges_um"]
    lines = ["| wear setting | members | Hausdorff %g -> %g mm | %g -> %g mm | seed floor (%g mm) | converged |"
             % (e[0] / 1e3, e[1] / 1e3, e[1] / 1e3, e[2] / 1e3, e[2] / 1e3),
             "|---|---|---|---|---|---|"]
    for v in res["variants"]:
        for n, p in v["pools"].items():
            if "refused" in p:
                lines.append("| %s | %s | erosion refused on the %s mesh(es): %s | | | |" % (
                    v["label"], n, ", ".join(p["refused"]), "; ".join(sorted(set(p["refused"].values())))))
                continue
            s = p["refinement_hausdorff_um"]
            lines.append("| %s | %s | %.1f um | %.1f um | %.1f um | %s |" % (
                v["label"], n, s[0], s[1], p["floor_hausdorff_um"], "yes" if p["converged"] else "no"))
    lines += ["", "| wear setting (1 member) | mesh | alpha | largest W_E | largest node motion | "
              "calibration rel. error | erode wall time |", "|---|---|---|---|---|---|---|"]
    for v in res["variants"]:
        for edge, m in v["pools"]["1"].get("per_mesh", {}).items():
            rse = m["calibration_relative_error"]
            lines.append("| %s | %g mm | %.4g | %.1f um | %.1f um | %s | %.1f s |" % (
                v["label"], int(edge) / 1e3, m["alpha"], m["max_wear_m"] * 1e6, m["max_node_motion_m"] * 1e6,
                "given" if rse is None else "%.2f" % rse, m["erode_wall_s"]))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("action", choices=["flows", "report"])
    p.add_argument("--dir", default=os.path.join(ROOT, "checkpoints", "refine-mini"))
    p.add_argument("--threads", default="1")
    p.add_argument("--results", default=None, help="report: where results.json goes (default in --dir)")
    args = p.parse_args()
    os.chdir(ROOT)
    {"flows": cmd_flows, "report": cmd_report}[args.action](args)


if __name__ == "__main__":
    main()
