#!/usr/bin/python3
"""Speed against accuracy: a grid of fidelity settings, each run for one wear window from the
same settled bed and compared with a reference run at the finest settings.

Run with Debian's Python (h5py, matplotlib, numpy):

    /usr/bin/python3 tools/study.py run   [--plan mini] [--dir checkpoints/study-mini] [--threads 1]
    /usr/bin/python3 tools/study.py time   [--plan mini] [--steps 10000]  (on an idle machine)
    /usr/bin/python3 tools/study.py report [--plan mini] [--dir checkpoints/study-mini]
    /usr/bin/python3 tools/study.py tables [--plan mini] [--results docs/results/study-mini.json]
    /usr/bin/python3 tools/study.py noise  [--plan mini] [--members 8] [--revolutions 2]

`run` is resumable: a run whose end checkpoint exists is not run again, so a killed study goes
on where it stopped. Each run is a `wearstep fork` of a settled start (with the knob changed)
followed by one `wearstep step`; the cost is that step's wall time (its provenance), one wear
window at the setting, or, after `time`, each start stepped a few thousand steps back to back and
scaled to its window (a long study shares the machine with other work; the timing pass does not). `report` compares every run's end checkpoint with the reference's:

  shear_L2    relative L2 difference of the mean shear power field. Fields of different meshes
              are compared on common bins: each face of the box blade is cut into 1 mm squares,
              and each triangle's power is shared among its bins by area (16 sub-triangles).
  shear_hot   relative error of the power of the reference's hottest bin (it sets the deepest
              wear and the calibrated alpha).
  torque      relative error of the window's mean blade torque.
  bed         relative error of the bed height at the end of the window.
  hausdorff   symmetric Hausdorff distance of the worn blade to the reference's worn blade
              (`wearstep diff`, CGAL), in um. All runs use the reference's calibrated alpha
              (scaled by the triangle-area ratio on another mesh), so wear depths compare.

The noise floor is the same set of errors for the reference forked with other seeds
(`wearstep fork --seed`): a setting differs from the reference only where its error is above
that floor. `report` writes results.json, table.md (the table of docs/speed-accuracy.md) and
speed-accuracy.png (cost against each error, one colour per knob, Pareto front marked).
`tables` writes table.md and speed-accuracy.png again from a results.json alone (the study's
committed raw results are docs/results/study-PLAN.json), without the checkpoints.
"""

import argparse
import itertools
import json
import math
import os
import platform
import subprocess
import sys
import time

try:
    import numpy as np
    import h5py  # noqa: F401  (imported where used; checked here so a missing one is one line)
    import matplotlib  # noqa: F401
except ImportError as e:
    print(f"study.py: error: {sys.executable} cannot import {e.name or e}; run the script with "
          "Debian's /usr/bin/python3 and install its packages: apt-get install python3-h5py "
          "python3-matplotlib python3-numpy", file=sys.stderr)
    sys.exit(1)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# WEARSTEP_BIN: a copy of the binary, so that a rebuild during a long study does not change it.
WEARSTEP = os.environ.get("WEARSTEP_BIN", os.path.join(ROOT, "build", "wearstep"))

# The mini-sq super-quadric plans' shared bed, as the benchmark's mini-sq start (bench/bench.sh):
# settled 0.15 s, 0.13 s of it as bounding spheres, then 0.12 revolution, at t_c/20 (the case's
# time step when the first of these studies was made; it has t_c/10 since). Plans with the same
# base_init may share base-edge500um.h5.
MINI_SQ_BED = ["time.settle_s=0.15", "time.proxy_settle_s=0.13", "time.warmup_revolutions=0.12",
               "time.steps_per_collision=20"]


def own_bed_run(knob, seed, init=(), change=None):
    """A run from a bed of its own, made by `wearstep init` with the plan's base_init, the settings
    in init and init seed `seed` (labelled "init" for seed 1, "init seed N" otherwise)."""
    label = "init" if seed == 1 else "init seed %d" % seed
    seed_set = [] if seed == 1 else ["init.seed=%d" % seed]
    return (knob, label, dict(change or {}), None, list(init) + seed_set)


# A window of a half-bowl bed of its own can wear far more than the reference's under the pinned
# paper law, and its erosion then misses the 5% mass balance: the check is widened for these runs
# (it decides whether the mesh is accepted, not how it moves; docs/speed-accuracy.md).
def half_bowl_bed_run(seed):
    return own_bed_run("half bowl", seed, ["bowl.symmetry=half"], {"wear.mass_balance_tolerance": "0.2"})


# Whole windows of the half bowl against the full bowl as two samples of each quantity (the
# table's last lines): the half-bowl runs against the reference, its seed forks and the full
# bowl's beds of their own.
COMPARE_BOWLS = {"quantities": [("mean_torque_N_m", "mean blade torque", "mN m", 1e3),
                                ("mean_shear_power_W", "blade shear power", "mW", 1e3),
                                ("bed_height_m", "bed height", "mm", 1e3),
                                ("mean_particle_z_m", "mean particle height", "mm", 1e3),
                                ("bed_turn", "bed's angular speed / blade's", "", 1.0),
                                ("riders_start", "particles over the blade, window's start", "", 1.0),
                                ("riders", "particles over the blade, window's end", "", 1.0),
                                ("riders_busier_arm", "of them over the busier arm", "", 1.0),
                                ("riders_lesser_arm", "of them over the other arm", "", 1.0)],
                 "a": ("half bowl", ["half bowl"]),
                 "b": ("full bowl", ["reference", "noise", "bed"])}


# The reference: the finest settings the study affords on the case. Every run changes one knob
# of it (to something cheaper), except `defaults`, which is the case file's own settings.
PLANS = {
    "mini": {
        "case": "cases/mini.ini",
        "ref_edge_m": 0.00025,
        "reference": {"contact.k_n_N_per_m": "8000", "time.steps_per_collision": "40",
                      "time.window_revolutions": "2"},
        "seeds": [1, 2],
        "runs": [
            ("dt", "t_c/20", {"time.steps_per_collision": "20"}, None),
            ("dt", "t_c/10", {"time.steps_per_collision": "10"}, None),
            ("dt", "t_c/5", {"time.steps_per_collision": "5"}, None),
            ("k_n", "2000 N/m", {"contact.k_n_N_per_m": "2000"}, None),
            ("k_n", "500 N/m", {"contact.k_n_N_per_m": "500"}, None),
            ("window", "1 rev", {"time.window_revolutions": "1"}, None),
            ("window", "0.5 rev", {"time.window_revolutions": "0.5"}, None),
            ("edge", "0.5 mm", {}, 0.0005),
            ("edge", "1 mm", {}, 0.001),
            # cases/mini.ini's own settings (k_n 2000 N/m, t_c/10, 0.5 mm edge).
            ("defaults", "case file", {"contact.k_n_N_per_m": "2000",
                                       "time.steps_per_collision": "10"}, 0.0005),
        ],
    },
    # Ensembles (wearstep flow + erode) against the mini plan's reference, in its folder (the
    # reference is shared; the seed forks' noise floor is read from the mini plan's committed
    # results after checking that this reference is the same run, so they need not run again).
    # A run's sixth field {"members": N} makes it N forks --seed seed_base+k of the start, each
    # flowed, pooled by one erode; its cost is the members' summed cost (core-seconds).
    "mini-ensemble": {
        "case": "cases/mini.ini",
        "ref_edge_m": 0.00025,
        "reference": {"contact.k_n_N_per_m": "8000", "time.steps_per_collision": "40",
                      "time.window_revolutions": "2"},
        "seeds": [],
        "floor_from": "docs/results/study-mini.json",
        "runs": [
            ("ensemble", "4 x 0.5 rev", {"time.window_revolutions": "0.5"}, None, (),
             {"members": 4, "seed_base": 10}),
        ],
    },
    # The half bowl (bowl.symmetry = half) against the full bowl from the same settled start, at
    # the case file's own settings; the seed fork gives the noise floor at these settings.
    "mini-half": {
        "case": "cases/mini.ini",
        "ref_edge_m": 0.0005,
        "reference": {"time.window_revolutions": "2"},
        "seeds": [1, 2],
        "runs": [
            ("half bowl", "half", {"bowl.symmetry": "half"}, None),
        ],
    },
    # The half bowl with spheres over whole windows from beds of its own (init in the half bowl),
    # against full-bowl beds of their own: what mini-sq-half-2rev measures with super-quadrics,
    # at the case file's own settings.
    "mini-half-beds": {
        "case": "cases/mini.ini",
        "ref_edge_m": 0.0005,
        "reference": {"time.window_revolutions": "2"},
        "seeds": [1, 2],
        "compare": COMPARE_BOWLS,
        "runs": [half_bowl_bed_run(s) for s in range(1, 7)] + [own_bed_run("bed", s) for s in range(2, 6)],
    },
    # Super-quadric contact tolerance on mini-sq, short windows (a 2-revolution super-quadric
    # window takes ~40 min here): the start is the benchmark's (settled 0.15 s, 0.13 s of it
    # as bounding spheres, then 0.12 revolution).
    "mini-sq": {
        "case": "cases/mini-sq.ini",
        "base_init": MINI_SQ_BED,
        "ref_edge_m": 0.0005,
        "reference": {"time.window_revolutions": "0.1", "time.steps_per_collision": "20"},
        "seeds": [1],
        "runs": [
            # The cases' tolerance before 2026-12-18 (the reference now has 1e-12).
            ("sq tolerance", "1e-10", {"superquadric.tolerance": "1e-10"}, None),
            ("sq tolerance", "1e-6", {"superquadric.tolerance": "1e-6"}, None),
            ("sq tolerance", "1e-3", {"superquadric.tolerance": "1e-3"}, None),
            # The same case with spheres of the same diameters (equivalent-volume diameters of
            # the super-quadrics), settled and warmed up as the super-quadric start was.
            ("shape", "spheres", {}, None, ["particles.shape=sphere", "time.settle_s=0.15",
                                            "time.proxy_settle_s=0", "time.warmup_revolutions=0.12"]),
        ],
    },
    # The half bowl and the time step with super-quadrics against the full bowl at the case's
    # t_c/20, from the mini-sq plan's start (the same base_init, so base-edge500um.h5 may be
    # shared with it), 0.1-revolution windows, two seeds for the floor.
    "mini-sq-half": {
        "case": "cases/mini-sq.ini",
        "base_init": MINI_SQ_BED,
        "ref_edge_m": 0.0005,
        "reference": {"time.window_revolutions": "0.1", "time.steps_per_collision": "20"},
        "seeds": [1, 2],
        "runs": [
            ("half bowl", "half", {"bowl.symmetry": "half"}, None),
            ("dt", "t_c/10", {"time.steps_per_collision": "10"}, None),
            ("half bowl, dt", "half, t_c/10", {"bowl.symmetry": "half", "time.steps_per_collision": "10"}, None),
        ],
    },
    # The half bowl with super-quadrics over whole windows (2 revolutions at the case's t_c/10),
    # from the mini-sq-half plan's start (the same base_init: base-edge500um.h5 may be copied in
    # from that plan's folder), against two seed forks: once converted by `fork` from the full
    # bowl's bed, and from beds made by `init` in the half bowl, beside full-bowl beds of their
    # own (how far an independent bed lands).
    "mini-sq-half-2rev": {
        "case": "cases/mini-sq.ini",
        "base_init": MINI_SQ_BED,
        "ref_edge_m": 0.0005,
        "reference": {"time.window_revolutions": "2", "time.steps_per_collision": "10"},
        "seeds": [1, 2],
        "compare": COMPARE_BOWLS,
        "runs": [
            ("half bowl", "fork", {"bowl.symmetry": "half"}, None),
            half_bowl_bed_run(1),
            own_bed_run("bed", 2),
            half_bowl_bed_run(2),
            own_bed_run("bed", 3),
            half_bowl_bed_run(3),
            half_bowl_bed_run(4),
            own_bed_run("bed", 4),
            half_bowl_bed_run(5),
            own_bed_run("bed", 5),
            half_bowl_bed_run(6),
            own_bed_run("bed", 6),
            half_bowl_bed_run(7),
            half_bowl_bed_run(8),
        ],
    },
    # The time step with super-quadrics on case 3's half bowl (a bed made by init in the half
    # bowl, as the benchmark's start: settled 0.15 s, 0.13 s of it as bounding spheres, then 0.12
    # revolution), 0.1-revolution windows, two seeds for the floor.
    "case3-sq-half": {
        "case": "cases/case3.ini",
        "base_init": ["bowl.symmetry=half", "time.settle_s=0.15", "time.proxy_settle_s=0.13",
                      "time.warmup_revolutions=0.12"],
        "ref_edge_m": 0.0005,
        "reference": {"time.window_revolutions": "0.1", "time.steps_per_collision": "20"},
        "seeds": [1, 2],
        "runs": [
            ("dt", "t_c/10", {"time.steps_per_collision": "10"}, None),
        ],
    },
    # A smoke test of the tool itself (the `study` CTest entry): seconds, not evidence.
    "tiny": {
        "case": "tests/cases/tiny.ini",
        "ref_edge_m": 0.0005,
        "reference": {"time.steps_per_collision": "20", "time.window_revolutions": "0.04"},
        "seeds": [1],
        "runs": [
            ("dt", "t_c/10", {"time.steps_per_collision": "10"}, None),
            ("edge", "1 mm", {}, 0.001),
        ],
    },
    # Case 3 is ~15x the particles of mini: a partial grid (one window of a reference and the
    # cheapest settings) is what a few hours allow.
    "case3": {
        "case": "cases/case3.ini",
        # As the benchmark's case-3 sphere start (bench/bench.sh), which may be copied in as
        # base-edge500um.h5 to save the ~35 min init.
        "base_init": ["particles.shape=sphere", "time.settle_s=0.15", "time.warmup_revolutions=0.1"],
        "ref_edge_m": 0.0005,
        "reference": {"time.steps_per_collision": "20", "time.window_revolutions": "0.5"},
        "seeds": [1],
        "runs": [
            ("dt", "t_c/10", {"time.steps_per_collision": "10"}, None),
            ("window", "0.25 rev", {"time.window_revolutions": "0.25"}, None),
        ],
    },
}

# Every run of every plan uses the paper's per-triangle wear law, unsmoothed and calibrated to the
# paper's 0.25 mm on the hottest triangle, as the committed studies were made (the case files moved
# to the smoothed per-area law and a 0.1 mm target later, docs/speed-accuracy.md): the worn-blade
# error compares depths made by the same law, and a rerun reproduces the committed references.
PINNED = {"wear.law": "per_triangle", "wear.smoothing_length_m": "0", "wear.calibration": "max",
          "wear.target_depth_m": "0.00025"}

BIN_M = 0.001
COARSE_BIN_M = 0.004  # bins of 4 mm: the radial wear profile, with less sampling noise


def log(msg):
    print(time.strftime("%H:%M:%S ") + msg, flush=True)


def wearstep(*args, capture=False, ok=(0,)):
    cmd = [WEARSTEP] + [str(a) for a in args]
    if capture:
        out = subprocess.run(cmd, check=False, capture_output=True, text=True)
        if out.returncode not in ok:
            sys.exit("study: `%s` failed (exit %d): %s" % (" ".join(cmd), out.returncode,
                                                           out.stderr.strip()[-2000:]))
        return out.stdout
    r = subprocess.run(cmd, check=False)
    if r.returncode != 0:
        sys.exit("study: `%s` failed (exit %d)" % (" ".join(cmd), r.returncode))
    return None


def sets(d):
    out = []
    for k, v in d.items():
        out += ["--set", "%s=%s" % (k, v)]
    return out


def inspect(path):
    return json.loads(wearstep("inspect", "--json", path, capture=True))


def run_name(knob, label):
    return (knob + "-" + label).replace("/", "").replace(" ", "").replace(".", "p")


def base_path(d, edge_m, init_sets=()):
    tag = "".join("-%s%s" % (x.split("=")[0].split(".")[-1], x.split("=")[1].replace(".", "p"))
                  for x in init_sets)
    return os.path.join(d, "base-edge%gum%s.h5" % (edge_m * 1e6, tag))


def plan_runs(plan):
    """(name, knob, label, settings, edge, seed) for every run, reference and seeds first.
    A plan's run is (knob, label, fork settings, blade edge or None[, init settings]): init
    settings (e.g. another particle shape) make the run start from its own bed."""
    ref = dict(plan["reference"])
    runs = [("reference", "reference", "", ref, plan["ref_edge_m"], None)]
    for s in plan["seeds"]:
        runs.append(("seed%d" % s, "noise", "seed %d" % s, ref, plan["ref_edge_m"], s))
    for entry in plan["runs"]:
        knob, label, change, edge = entry[:4]
        st = dict(ref)
        st.update(change)
        runs.append((run_name(knob, label), knob, label, st, edge or plan["ref_edge_m"], None))
        INIT_SETS[runs[-1][0]] = tuple(entry[4]) if len(entry) > 4 else ()
        if len(entry) > 5:
            ENSEMBLE[runs[-1][0]] = dict(entry[5])
    return runs


INIT_SETS = {}  # run name -> init settings of its own bed (filled by plan_runs)
ENSEMBLE = {}   # run name -> {"members": N, "seed_base": S} for ensemble runs (filled by plan_runs)


def member_paths(d, name):
    """Start and flowed member files of an ensemble run."""
    n = ENSEMBLE[name]["members"]
    return [(os.path.join(d, "%s-m%d-start.h5" % (name, k)), os.path.join(d, "%s-m%d.h5" % (name, k)))
            for k in range(1, n + 1)]


def cmd_run(args):
    plan = PLANS[args.plan]
    d = args.dir
    os.makedirs(d, exist_ok=True)
    if not os.access(WEARSTEP, os.X_OK):
        sys.exit("study: %s not found; build first (README)" % WEARSTEP)
    runs = plan_runs(plan)
    if args.only:
        runs = [r for r in runs if r[0] in args.only.split(",") or r[0] == "reference"]
    if args.no_reference:  # another process runs it (ensemble members may flow meanwhile)
        runs = [r for r in runs if r[0] != "reference"]
    alpha = None
    t0 = time.time()
    for i, (name, knob, label, st, edge, seed) in enumerate(runs):
        end = os.path.join(d, name + "-end.h5")
        if os.path.exists(end):
            if name == "reference":
                alpha = inspect(end)["wear"]["alpha_m_per_W"]
            continue
        init_sets = INIT_SETS.get(name, ())
        base = base_path(d, edge, init_sets)
        if not os.path.exists(base):
            log("init %s (edge %g mm%s)" % (base, edge * 1e3, "".join(", " + x for x in init_sets)))
            # The plan's own init settings (how its shared start is made), then the run's, which
            # replace the plan's for the same key (init refuses a key set twice).
            merged = {}
            for x in list(plan.get("base_init", ())) + list(init_sets):
                merged[x.split("=", 1)[0]] = x
            all_sets = list(merged.values())
            wearstep("init", plan["case"], "-o", base, "--set", "blade.edge_length_m=%g" % edge,
                     *[a for x in all_sets for a in ("--set", x)],
                     "--threads", args.threads, "--quiet", "--force")
        start = os.path.join(d, name + "-start.h5")
        fork_sets = dict(PINNED)
        fork_sets.update(st)
        if name in ENSEMBLE:
            # The members' windows do not depend on alpha, so they may flow before the
            # reference has calibrated it; each flowed member is forked with it before erode.
            ens = ENSEMBLE[name]
            members = member_paths(d, name)
            for k, (mstart, mflow) in enumerate(members, start=1):
                if os.path.exists(mflow):
                    continue
                wearstep("fork", base, "-o", mstart, *sets(fork_sets), "--seed", ens["seed_base"] + k,
                         "--force", capture=True)
                log("[%d/%d] flow %s member %d of %d, %.0f min so far" % (
                    i + 1, len(runs), name, k, len(members), (time.time() - t0) / 60))
                wearstep("flow", mstart, "-o", mflow, "--threads", args.threads, "--quiet", "--force")
            if alpha is None:
                ref_end = os.path.join(d, "reference-end.h5")
                if not os.path.exists(ref_end):
                    log("  %s flowed; its erosion waits for the reference's alpha" % name)
                    continue
                alpha = inspect(ref_end)["wear"]["alpha_m_per_W"]
            with_alpha = []
            for k, (_, mflow) in enumerate(members, start=1):
                dst = os.path.join(d, "%s-m%d-alpha.h5" % (name, k))
                wearstep("fork", mflow, "-o", dst, "--set", "wear.alpha_m_per_W=%r" % (
                    alpha * (plan["ref_edge_m"] / edge) ** 2), "--force", capture=True)
                with_alpha.append(dst)
            wearstep("erode", *with_alpha, "-o", end, "--threads", args.threads, "--quiet", "--force",
                     capture=True)
            log("  %s done: members %s s" % (name, ", ".join(
                "%.0f" % inspect(m)["provenance"]["wall_time_s"] for _, m in members)))
            continue
        if name != "reference":
            if alpha is None:
                sys.exit("study: the reference must run first (its alpha is every run's alpha)")
            # W_E = alpha S_E with S_E the power of a whole triangle: a mesh with triangles k times
            # larger in area collects k times the power per triangle, so the same wear depth
            # needs alpha / k. Runs on another mesh scale the reference's alpha by the area ratio.
            fork_sets["wear.alpha_m_per_W"] = repr(alpha * (plan["ref_edge_m"] / edge) ** 2)
        extra = ["--seed", seed] if seed is not None else []
        wearstep("fork", base, "-o", start, *sets(fork_sets), *extra, "--force", capture=True)
        log("[%d/%d] step %s (%s %s), %.0f min so far" % (i + 1, len(runs), name, knob, label,
                                                          (time.time() - t0) / 60))
        wearstep("step", start, "-o", end, "--threads", args.threads, "--quiet", "--force")
        if name == "reference":
            alpha = inspect(end)["wear"]["alpha_m_per_W"]
        log("  %s done: %.0f s" % (name, inspect(end)["provenance"]["wall_time_s"]))


def cmd_time(args):
    """Cost without the noise of a busy machine: each run's start, stepped --max-steps N back to
    back (nothing else should run meanwhile), scaled to the run's window. Writes timing.json."""
    plan = PLANS[args.plan]
    d = args.dir
    timing = {"steps": int(args.steps), "threads": int(args.threads), "date_utc": time.strftime(
        "%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "runs": {}}
    tmp = os.path.join(d, "timing-scratch.h5")
    for name, knob, label, st, edge, seed in plan_runs(plan):
        start, end = os.path.join(d, name + "-start.h5"), os.path.join(d, name + "-end.h5")
        members = 1
        if name in ENSEMBLE:  # the first member's start; the cost is every member's
            start, members = member_paths(d, name)[0][0], ENSEMBLE[name]["members"]
        if not (os.path.exists(start) and os.path.exists(end)):
            continue
        out = wearstep("step", start, "-o", tmp, "--max-steps", args.steps, "--threads", args.threads,
                       "--quiet", "--force", capture=True)
        rate = None
        for line in out.splitlines():
            if "M particle-steps/s" in line:
                rate = float(line.split("M particle-steps/s")[0].split()[-1]) * 1e6
        if rate is None:
            sys.exit("study: no particle-steps/s in the output of step %s" % start)
        info = inspect(end)
        window_s = members * info["window"]["steps_total"] * info["particles"] / rate
        timing["runs"][name] = {"particle_steps_per_s": rate, "window_s": window_s,
                                "particles": info["particles"]}
        log("%-22s %.3g M p-steps/s, %.4g s per window (%d particles)" % (
            name, rate / 1e6, window_s, info["particles"]))
    if os.path.exists(tmp):
        os.remove(tmp)
    with open(os.path.join(d, "timing.json"), "w") as f:
        json.dump(timing, f, indent=1)


# ---- comparison -----------------------------------------------------------------------------

def binned_power(path, bin_m=BIN_M):
    """Mean shear power (W) per (face, bin_m square) bin of the blade, from the original mesh."""
    import h5py
    with h5py.File(path, "r") as f:
        V = f["/blade/V_original_m"][...]
        F = f["/blade/F"][...]
        E = f["/tally/shear_energy_J"][...]
    info = inspect(path)
    # A pooled tally (wearstep erode of N members) sums N windows: its mean is over N times one.
    elapsed = info["window"]["elapsed_s"] * info["window"].get("members", 1)
    P = E / elapsed
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(b - a, c - a)
    axis = np.argmax(np.abs(n), axis=1)
    sign = np.sign(n[np.arange(len(n)), axis]).astype(int)
    face = axis * 2 + (sign > 0)
    bins = {}
    k = 4  # 4 x 4 = 16 sub-triangles per triangle, power shared evenly
    pts = []
    for i in range(k):
        for j in range(k - i):
            pts.append(((i + 1 / 3) / k, (j + 1 / 3) / k))
            if i + j < k - 1:
                pts.append(((i + 2 / 3) / k, (j + 2 / 3) / k))
    w = 1.0 / len(pts)
    for (u, v) in pts:
        p = a + u * (b - a) + v * (c - a)
        cell = np.floor(p / bin_m).astype(np.int64)
        keys = np.stack([face, cell[:, 0], cell[:, 1], cell[:, 2]], axis=1)
        for key, pw in zip(map(tuple, keys), P * w):
            bins[key] = bins.get(key, 0.0) + pw
    return bins, info


def field_l2(bins, ref_bins):
    keys = sorted(set(bins) | set(ref_bins))
    x = np.array([bins.get(k, 0.0) for k in keys])
    r = np.array([ref_bins.get(k, 0.0) for k in keys])
    return float(np.linalg.norm(x - r) / np.linalg.norm(r)), x, r


def rider_arms(c):
    """Particles riding over each arm of the blade at checkpoint c (centre above the blade's top
    by more than one particle diameter, d_max, and within d_max of its mid-plane), the busier arm
    first. A half bowl holds one arm's particles (the other's are their images): both counts."""
    d = c.case_float("particles", "d_max_m")
    top = c.case_float("blade", "height_m") + c.case_float("blade", "floor_clearance_m")
    along = c.x[:, 0] * np.cos(c.angle) + c.x[:, 1] * np.sin(c.angle)
    across = -c.x[:, 0] * np.sin(c.angle) + c.x[:, 1] * np.cos(c.angle)
    over = (c.x[:, 2] > top + d) & (np.abs(across) < d)
    if c.case.get("bowl", {}).get("symmetry") == "half":
        n = int(np.count_nonzero(over))
        return n, n
    a, b = int(np.count_nonzero(over & (along > 0))), int(np.count_nonzero(over & (along <= 0)))
    return max(a, b), min(a, b)


def riders(c):
    """Particles riding over the blade at checkpoint c (rider_arms), per full bowl."""
    return sum(rider_arms(c))


def bed_state(path):
    """The bed at a checkpoint: its mean angular speed about the bowl axis as a fraction of the
    blade's (plots.py's measure; 1: it turns with the blade as one body), its particles' mean
    height, and the particles riding over the blade at the window's start and end."""
    import plots
    c = plots.Checkpoint(path)
    start = path[:-len("-end.h5")] + "-start.h5" if path.endswith("-end.h5") else None
    busier, lesser = rider_arms(c)
    out = {"bed_turn": plots.bed_turn_fraction(c), "mean_particle_z_m": float(c.x[:, 2].mean()),
           "riders": busier + lesser, "riders_busier_arm": busier, "riders_lesser_arm": lesser}
    if start and os.path.exists(start):
        out["riders_start"] = riders(plots.Checkpoint(start))
    return out


def errors(path, ref_bins, ref_info, ref_end, ref_coarse=None):
    bins, info = binned_power(path)
    l2, x, r = field_l2(bins, ref_bins)
    l2_coarse = field_l2(binned_power(path, COARSE_BIN_M)[0], ref_coarse)[0] if ref_coarse else l2
    hot = int(np.argmax(r))
    diff = json.loads(wearstep("diff", "--json", path, ref_end, capture=True, ok=(0, 1)))
    tq, tq_ref = info["blade"]["mean_torque_N_m"], ref_info["blade"]["mean_torque_N_m"]
    return {
        "shear_L2": l2,
        "shear_L2_coarse": l2_coarse,
        "shear_hot": float(abs(x[hot] - r[hot]) / r[hot]),
        "torque": abs(tq - tq_ref) / abs(tq_ref),
        "bed": abs(info["bed_height_m"] - ref_info["bed_height_m"]) / ref_info["bed_height_m"],
        "hausdorff_um": diff["blade"]["hausdorff_m"] * 1e6,
        "wall_s": info["provenance"]["wall_time_s"],
        "threads": info["provenance"]["threads"],
        "mean_torque_N_m": tq,
        "mean_shear_power_W": info["tally"]["mean_shear_power_W"],
        "bed_height_m": info["bed_height_m"],
        "largest_overlap_m": info["largest_overlap_m"]["any"],
        "dt_s": info["window"]["dt_s"],
        "window_steps": info["window"]["steps_total"],
        **bed_state(path),
    }


METRICS = [("shear_L2", "shear power field, relative L2", 100, "%"),
           ("shear_L2_coarse", "shear power on 4 mm bins, relative L2", 100, "%"),
           ("shear_hot", "hottest bin's shear power", 100, "%"),
           ("torque", "mean blade torque", 100, "%"),
           ("bed", "bed height", 100, "%"),
           ("hausdorff_um", "worn blade, Hausdorff to reference", 1, "um")]


def pareto(points):
    """Indices of the points not beaten on both cost and error (lower is better on both)."""
    keep = []
    for i, (c, e) in enumerate(points):
        if not any((c2 <= c and e2 <= e) and (c2 < c or e2 < e) for c2, e2 in points):
            keep.append(i)
    return sorted(keep, key=lambda i: points[i][0])


def cmd_report(args):
    plan = PLANS[args.plan]
    d = args.dir
    ref_end = os.path.join(d, "reference-end.h5")
    if not os.path.exists(ref_end):
        sys.exit("study: %s missing: run `study.py run` first" % ref_end)
    ref_bins, ref_info = binned_power(ref_end)
    ref_coarse = binned_power(ref_end, COARSE_BIN_M)[0]
    results = {"plan": args.plan, "case": plan["case"], "reference": plan["reference"],
               "reference_edge_m": plan["ref_edge_m"],
               "reference_run": {"wall_s": ref_info["provenance"]["wall_time_s"],
                                 "threads": ref_info["provenance"]["threads"],
                                 "host": ref_info["provenance"]["host"],
                                 "date_utc": ref_info["provenance"]["created_utc"],
                                 "mean_torque_N_m": ref_info["blade"]["mean_torque_N_m"],
                                 "mean_shear_power_W": ref_info["tally"]["mean_shear_power_W"],
                                 "bed_height_m": ref_info["bed_height_m"],
                                 "alpha_m_per_W": ref_info["wear"]["alpha_m_per_W"],
                                 "dt_s": ref_info["window"]["dt_s"], **bed_state(ref_end)},
               "machine": {"cpus": os.cpu_count(), "platform": platform.platform()},
               "runs": []}
    for name, knob, label, st, edge, seed in plan_runs(plan)[1:]:
        end = os.path.join(d, name + "-end.h5")
        if not os.path.exists(end):
            continue
        e = errors(end, ref_bins, ref_info, ref_end, ref_coarse)
        e.update({"name": name, "knob": knob, "label": label})
        if name in ENSEMBLE:
            # erode's own wall time is the erosion; the window's is the members' flows.
            walls = [inspect(m)["provenance"]["wall_time_s"] for _, m in member_paths(d, name)]
            e.update({"members": len(walls), "member_wall_s": walls, "wall_s": sum(walls)})
        results["runs"].append(e)
    tpath = os.path.join(d, "timing.json")
    if os.path.exists(tpath):
        with open(tpath) as f:
            timing = json.load(f)
        results["timing"] = {k: timing[k] for k in ("steps", "threads", "date_utc")}
        t = timing["runs"]
        results["reference_run"]["cost_s"] = t["reference"]["window_s"]
        for r in results["runs"]:
            r["cost_s"] = t[r["name"]]["window_s"] if r["name"] in t else r["wall_s"]
    else:
        results["reference_run"]["cost_s"] = results["reference_run"]["wall_s"]
        for r in results["runs"]:
            r["cost_s"] = r["wall_s"]
    noise = [r for r in results["runs"] if r["knob"] == "noise"]
    floor = {m: max([r[m] for r in noise], default=float("nan")) for m, _, _, _ in METRICS}
    if plan.get("floor_from"):
        floor = borrowed_floor(plan, results)
    results["noise_floor"] = floor
    for r in results["runs"]:
        r["above_noise"] = {m: bool(r[m] > floor[m]) for m, _, _, _ in METRICS}
    with open(os.path.join(d, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    write_table(results, os.path.join(d, "table.md"))
    chart(results, os.path.join(d, "speed-accuracy.png"))
    if "compare" in PLANS[results["plan"]]:
        riders_chart(results, os.path.join(d, "riders.png"))
    log("wrote %s/results.json, table.md, speed-accuracy.png%s" % (
        d, ", riders.png" if "compare" in PLANS[results["plan"]] else ""))


def borrowed_floor(plan, results):
    """The noise floor of another plan's committed results with the same reference: valid only
    if this reference is that run (a run is deterministic, so its figures agree to the digit)."""
    path = os.path.join(ROOT, plan["floor_from"])
    with open(path) as f:
        other = json.load(f)
    mine, theirs = results["reference_run"], other["reference_run"]
    for key in ("mean_torque_N_m", "mean_shear_power_W", "bed_height_m", "alpha_m_per_W", "dt_s"):
        if not abs(mine[key] - theirs[key]) <= 1e-8 * abs(theirs[key]):
            sys.exit("study: the reference's %s is %r here and %r in %s: not the same run, so its "
                     "noise floor does not apply" % (key, mine[key], theirs[key], path))
    if other["reference"] != results["reference"] or other["reference_edge_m"] != results["reference_edge_m"]:
        sys.exit("study: %s has another reference (%s)" % (path, other["reference"]))
    results["noise_floor_from"] = plan["floor_from"]
    results["runs"] = [r for r in other["runs"] if r["knob"] == "noise"] + results["runs"]
    return other["noise_floor"]


def cmd_tables(args):
    """table.md and speed-accuracy.png from a results.json (by default the committed one)."""
    path = args.results or os.path.join(ROOT, "docs", "results", "study-%s.json" % args.plan)
    try:
        with open(path) as f:
            res = json.load(f)
    except OSError as e:
        sys.exit("study: cannot read %s: %s" % (path, e.strerror))
    except ValueError as e:
        sys.exit("study: %s is not a results JSON: %s" % (path, e))
    os.makedirs(args.dir, exist_ok=True)
    write_table(res, os.path.join(args.dir, "table.md"))
    chart(res, os.path.join(args.dir, "speed-accuracy.png"))
    if "compare" in PLANS.get(res["plan"], {}):
        riders_chart(res, os.path.join(args.dir, "riders.png"))
    log("wrote %s/table.md, speed-accuracy.png%s from %s" % (
        args.dir, ", riders.png" if "compare" in PLANS.get(res["plan"], {}) else "", path))


def rank_sum_p(a, b):
    """Exact two-sided p of the Wilcoxon-Mann-Whitney rank-sum test of samples a and b: the share
    of all ways to split the pooled values into groups of their sizes whose rank sum for the first
    group lies at least as far from its mean as a's does (tied values share their mean rank)."""
    pooled = sorted(a + b)
    n, k = len(pooled), len(a)
    if k == 0 or k == n:
        return float("nan")
    if math.comb(n, k) > 5_000_000:
        sys.exit("study: %d and %d windows are too many for the exact rank-sum test" % (k, n - k))
    rank = {}
    for v in set(pooled):
        first = pooled.index(v)
        rank[v] = first + 1 + (pooled.count(v) - 1) / 2.0
    ranks = [rank[v] for v in pooled]
    mean = k * (n + 1) / 2.0
    observed = abs(sum(rank[v] for v in a) - mean)
    hits = sum(1 for c in itertools.combinations(ranks, k) if abs(sum(c) - mean) >= observed - 1e-9)
    return hits / math.comb(n, k)


def compare_records(res, knobs):
    """The whole windows of one compare group: its runs, and the reference if the group names it."""
    runs = [r for r in res["runs"] if r["knob"] in knobs]
    return runs, runs + ([res["reference_run"]] if "reference" in knobs else [])


def comparison_lines(res):
    """The plan's two groups of whole windows ("compare"): how many of each group's runs are within
    the noise floor on the shear field and the worn blade, then for each quantity its median and
    range in each group and the exact rank-sum p."""
    spec = PLANS.get(res["plan"], {}).get("compare")
    if not spec:
        return []
    groups = []
    for name, knobs in (spec["a"], spec["b"]):
        runs, records = compare_records(res, knobs)
        judged = [r for r in runs if r["knob"] != "noise"]
        within = sum(1 for r in judged if not r["above_noise"]["shear_L2"] and not r["above_noise"]["hausdorff_um"])
        groups.append((name, records, within, len(judged)))
    lines = ["", "Whole windows compared: %s." % "; ".join(
        "%s %d (%d of its %d runs other than seed forks within the floor on the 1 mm shear field and "
        "the worn blade)" % (name, len(records), within, judged) for name, records, within, judged in groups)]
    lines += ["", "| quantity | %s | %s | exact rank-sum p |" % (groups[0][0], groups[1][0]), "|---|---|---|---|"]
    for q, what, unit, scale in spec["quantities"]:
        # (A quantity a run does not record, e.g. riders_start of a run without a start file,
        # leaves that run out of its row; the row says how many it has.)
        samples = [[r[q] for r in records if q in r] for _, records, _, _ in groups]
        if not all(samples):
            continue
        cells = []
        for x, (_, records, _, _) in zip(samples, groups):
            v = sorted(y * scale for y in x)
            cells.append("median %.3g (%.3g to %.3g)%s%s" % (
                float(np.median(v)), v[0], v[-1], " " + unit if unit else "",
                "" if len(v) == len(records) else ", %d runs" % len(v)))
        lines.append("| %s | %s | %.2g |" % (what, " | ".join(cells), rank_sum_p(*samples)))
    return lines


def write_table(res, path):
    ref = res["reference_run"]
    lines = ["Reference: %s with %s, edge %g mm: %.4g s per window on %d thread(s); mean torque "
             "%.4g N m, mean shear power %.4g W, bed %.2f mm, alpha %.3g m/W." % (
                 res["case"], ", ".join("%s = %s" % kv for kv in res["reference"].items()),
                 res["reference_edge_m"] * 1e3, ref["cost_s"],
                 res["timing"]["threads"] if "timing" in res else ref["threads"],
                 ref["mean_torque_N_m"], ref["mean_shear_power_W"], ref["bed_height_m"] * 1e3,
                 ref["alpha_m_per_W"]),
             "",
             "| knob | setting | s per window | cost vs ref | shear L2, 1 mm | shear L2, 4 mm | hottest bin "
             "| torque | bed | worn blade (Hausdorff) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["runs"]:
        cells = []
        for m, _, scale, unit in METRICS:
            v = r[m] * scale
            s = ("%.1f %s" % (v, unit)) if unit == "%" else ("%.1f um" % v)
            if r["knob"] != "noise" and not r["above_noise"][m]:
                s += " (noise)"
            cells.append(s)
        lines.append("| %s | %s | %.4g | %.3g | %s |" % (
            r["knob"], r["label"], r["cost_s"], r["cost_s"] / ref["cost_s"], " | ".join(cells)))
    lines.append("")
    lines.append("\"(noise)\": not above the noise floor (the largest error of the seed forks).")
    if "timing" in res:
        lines.append("Cost: s per window from `study.py time` (%d steps of each run's start, back to back, "
                     "%d thread(s), %s), scaled to the run's window." % (
                         res["timing"]["steps"], res["timing"]["threads"], res["timing"]["date_utc"]))
    else:
        lines.append("Cost: the wall time of each run's step (the machine may have been busy).")
    lines += comparison_lines(res)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def chart(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    runs = [r for r in res["runs"] if r["knob"] != "noise"]
    knobs = sorted(set(r["knob"] for r in runs))
    colours = dict(zip(knobs, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    fig, grid = plt.subplots(2, 3, figsize=(13, 8.6), sharey=True)
    axes = list(grid.flat)[:len(METRICS)]
    ref_wall = res["reference_run"]["cost_s"]
    for ax, (m, title, scale, unit) in zip(axes, METRICS):
        floor = res["noise_floor"][m] * scale
        if math.isfinite(floor):
            ax.axvspan(0, floor, color="0.88", zorder=0, label="noise floor (seeds)")
        ax.scatter([0], [ref_wall], marker="*", s=120, color="k", zorder=3, label="reference")
        for r in runs:
            ax.scatter(r[m] * scale, r["cost_s"], color=colours[r["knob"]], zorder=3,
                       label=r["knob"])
            ax.annotate(r["label"], (r[m] * scale, r["cost_s"]), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")
        pts = [(ref_wall, 0.0)] + [(r["cost_s"], r[m] * scale) for r in runs]
        front = pareto(pts)
        ax.plot([pts[i][1] for i in front], [pts[i][0] for i in front], "k--", lw=0.8,
                zorder=2, label="Pareto front")
        ax.set_xlabel("error of %s [%s]" % (title, unit))
        ax.set_title(title, fontsize=9)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    for ax in (grid[0][0], grid[1][0]):
        ax.set_ylabel("cost: wall time per window [s] (%d thread)" % (
            res["timing"]["threads"] if "timing" in res else res["reference_run"]["threads"]))
    handles, labels = axes[0].get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    fig.legend(uniq.values(), uniq.keys(), loc="lower center", ncol=len(uniq), fontsize=9,
               title="one knob changed from the reference")
    fig.suptitle("wearstep speed against accuracy, %s (reference at the finest settings; %s)" % (
        res["case"], res["reference_run"]["date_utc"][:10]), fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 0.96))
    fig.savefig(path, dpi=110)


def riders_chart(res, path):
    """The compare plan's particles over each arm of the blade at the window's end, busier arm
    against the other, one point per whole window: a half bowl's lie on the diagonal by
    construction, a full bowl's off it where its bed heaps onto one arm."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    spec = PLANS[res["plan"]]["compare"]
    fig, ax = plt.subplots(figsize=(5.6, 5.2))
    top = 1
    for (name, knobs), colour, marker in zip((spec["a"], spec["b"]), ("C1", "C0"), ("s", "o")):
        pts = [(r["riders_lesser_arm"], r["riders_busier_arm"]) for r in compare_records(res, knobs)[1]
               if "riders_busier_arm" in r]
        if pts:
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], color=colour, marker=marker, s=40,
                       label="%s (%d windows)" % (name, len(pts)), zorder=3)
            top = max(top, max(p[1] for p in pts))
    ax.plot([0, top * 1.05], [0, top * 1.05], "k:", lw=0.8, label="both arms alike")
    ax.set_xlim(0, top * 1.05)
    ax.set_ylim(0, top * 1.05)
    ax.set_xlabel("particles over the other arm, window's end")
    ax.set_ylabel("particles over the busier arm, window's end")
    ax.set_title("%s: particles riding over each arm of the blade" % res["case"], fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def tally_errors(path):
    """Per-triangle relative standard error of S_E of a checkpoint's tally: from the window's
    blocks (batch means) and, for a pooled tally, from the spread between its members (the
    formulas of docs/checkpoint.md's /tally section)."""
    import h5py
    with h5py.File(path, "r") as f:
        E = f["/tally/shear_energy_J"][...]
        open_J = f["/tally/shear_block_J"][...]
        sq = f["/tally/shear_block_sq_J2"][...]
        nb = float(f["/tally/blocks_done"][()])
        n = int(f["/tally/members"][()]) if "/tally/members" in f else 0
        m2 = f["/tally/member_shear_m2_J2"][...] if "/tally/member_shear_m2_J2" in f else None
    with np.errstate(divide="ignore", invalid="ignore"):
        closed = E - open_J
        mean = closed / nb
        var = np.maximum(0.0, (sq / nb - mean * mean) * nb / (nb - 1.0))
        blocks = np.where(closed > 0, np.sqrt(var / nb) / mean, np.nan)
        members = np.full_like(E, np.nan)
        if n >= 2 and m2 is not None:
            members = np.where(E > 0, np.sqrt(np.maximum(0.0, m2 / (n - 1.0)) / n) / (E / n), np.nan)
    return E, blocks, members


def upper_median(x):
    """The median as inspect takes it: element n/2 of the sorted finite values."""
    x = np.sort(x[np.isfinite(x)])
    return float(x[len(x) // 2]) if len(x) else float("nan")


def cmd_noise(args):
    """The noise of a pooled tally against the number of members: one start (init of the plan's
    case at its own settings), N forks --seed 1..N, each flowed for --revolutions, and erode of
    the first 1, 2, 4, ... N. Median relative standard error of S_E over the triangles with
    shear energy in every member (and over every touched triangle, as inspect counts them)."""
    plan = PLANS[args.plan]
    d = args.dir if args.dir_given else os.path.join(ROOT, "checkpoints", "noise-" + args.plan)
    os.makedirs(d, exist_ok=True)
    n_max = int(args.members)
    start = os.path.join(d, "start.h5")
    if not os.path.exists(start):
        log("init %s" % start)
        wearstep("init", plan["case"], "-o", start, *[a for x in args.init_set for a in ("--set", x)],
                 "--threads", args.threads, "--quiet", "--force")
    flows = []
    for k in range(1, n_max + 1):
        mstart, mflow = os.path.join(d, "m%d-start.h5" % k), os.path.join(d, "m%d.h5" % k)
        flows.append(mflow)
        if os.path.exists(mflow):
            continue
        wearstep("fork", start, "-o", mstart, "--seed", k, *sets(PINNED),
                 "--set", "time.window_revolutions=%s" % args.revolutions, "--force", capture=True)
        log("flow member %d of %d (%s rev)" % (k, n_max, args.revolutions))
        wearstep("flow", mstart, "-o", mflow, "--threads", args.threads, "--quiet", "--force")
    common = None
    for m in flows:
        E = tally_errors(m)[0]
        common = (E > 0) if common is None else (common & (E > 0))
    rows = []
    n = 1
    while n <= n_max:
        pooled = os.path.join(d, "pooled-%d.h5" % n)
        if not os.path.exists(pooled):
            wearstep("erode", *flows[:n], "-o", pooled, "--threads", args.threads, "--quiet", "--force")
        E, blocks, members = tally_errors(pooled)
        touched = E > 0
        row = {"members": n,
               "blocks_common": upper_median(blocks[common]),
               "blocks_touched": upper_median(blocks[touched]),
               "members_common": upper_median(members[common]) if n >= 2 else None,
               "members_touched": upper_median(members[touched]) if n >= 2 else None,
               "touched": int(touched.sum())}
        rows.append(row)
        n *= 2
    walls = [inspect(m)["provenance"]["wall_time_s"] for m in flows]
    res = {"case": plan["case"], "revolutions": args.revolutions, "common_triangles": int(common.sum()),
           "member_wall_s": walls, "threads": int(args.threads), "rows": rows}
    with open(os.path.join(d, "noise.json"), "w") as f:
        json.dump(res, f, indent=1)
    one = rows[0]["blocks_common"]
    print("%s, members of %s rev; median relative standard error of S_E over the %d triangles touched "
          "in all %d members (over every touched triangle in brackets)" % (
              plan["case"], args.revolutions, res["common_triangles"], n_max))
    print("| members | from the blocks | vs one member | 1/sqrt(N) | between members |")
    print("|---|---|---|---|---|")
    for r in rows:
        between = "—" if r["members_common"] is None else "%.3f (%.3f)" % (r["members_common"], r["members_touched"])
        print("| %d | %.3f (%.3f) | %.2f | %.2f | %s |" % (r["members"], r["blocks_common"], r["blocks_touched"],
                                                           r["blocks_common"] / one, r["members"] ** -0.5, between))


def cmd_selftest(args):
    """The tool's own test (ctest `study`): the tiny plan end to end, then checks that can fail."""
    import tempfile
    failures = []

    def check(ok, what):
        print(("ok    " if ok else "FAIL  ") + what, flush=True)
        if not ok:
            failures.append(what)

    with tempfile.TemporaryDirectory() as d:
        args.plan, args.dir, args.only = "tiny", d, ""
        cmd_run(args)
        args.steps = "200"
        cmd_time(args)
        cmd_report(args)
        ref_end = os.path.join(d, "reference-end.h5")
        import h5py
        bins, info = binned_power(ref_end)
        with h5py.File(ref_end, "r") as f:
            total = float(f["/tally/shear_energy_J"][...].sum()) / info["window"]["elapsed_s"]
        check(total > 0 and abs(sum(bins.values()) - total) <= 1e-12 * total,
              "binning keeps the total shear power (%.6g W in bins, %.6g W in the tally)" % (
                  sum(bins.values()), total))
        e = errors(ref_end, bins, info, ref_end)
        check(all(e[m] == 0 for m, _, _, _ in METRICS), "the reference against itself has no error: %s" % (
            {m: e[m] for m, _, _, _ in METRICS}))
        check(pareto([(1, 3), (2, 2), (3, 1), (2, 3), (3, 3)]) == [0, 1, 2], "Pareto front of a known set")
        with open(os.path.join(d, "results.json")) as f:
            res = json.load(f)
        names = [r["name"] for r in res["runs"]]
        check(names == ["seed1", "dt-t_c10", "edge-1mm"], "every run reported: %s" % names)
        check(all(math.isfinite(r[m]) for r in res["runs"] for m, _, _, _ in METRICS),
              "every error is a finite number")
        ref_run = res["reference_run"]
        check(ref_run["riders_busier_arm"] >= ref_run["riders_lesser_arm"] >= 0 and
              ref_run["riders_busier_arm"] + ref_run["riders_lesser_arm"] == ref_run["riders"],
              "riders per arm: busier first, summing to the bowl's (%d + %d = %d)" % (
                  ref_run["riders_busier_arm"], ref_run["riders_lesser_arm"], ref_run["riders"]))
        coarse = [r for r in res["runs"] if r["name"] == "dt-t_c10"][0]
        check(coarse["window_steps"] * 2 == info["window"]["steps_total"],
              "t_c/10 takes half the reference's steps (%d vs %d)" % (coarse["window_steps"],
                                                                    info["window"]["steps_total"]))
        check(coarse["shear_L2"] > 0, "a coarser time step changes the shear field")
        png = os.path.join(d, "speed-accuracy.png")
        with open(png, "rb") as f:
            head = f.read(8)
        check(head == b"\x89PNG\r\n\x1a\n" and os.path.getsize(png) > 10000,
              "the chart is a PNG of more than 10 kB (%d bytes)" % os.path.getsize(png))
        with open(os.path.join(d, "table.md")) as f:
            rows = [l for l in f if l.startswith("| ") and not l.startswith("| knob")]
        check(len(rows) == 3, "one table row per run (%d)" % len(rows))
        check(all("cost_s" in r and r["cost_s"] > 0 for r in res["runs"]) and "timing" in res,
              "the timing pass gives every run a cost")
        # The table again from results.json alone (what the committed raw results allow).
        again = os.path.join(d, "from-json")
        cmd_tables(argparse.Namespace(plan="tiny", results=os.path.join(d, "results.json"), dir=again))
        with open(os.path.join(d, "table.md")) as f1, open(os.path.join(again, "table.md")) as f2:
            check(f1.read() == f2.read(), "tables from results.json reproduce table.md")
        # A compare plan's riders chart, from its committed results.
        committed = os.path.join(ROOT, "docs", "results", "study-mini-sq-half-2rev.json")
        cmd_tables(argparse.Namespace(plan="mini-sq-half-2rev", results=committed, dir=os.path.join(d, "sq")))
        png = os.path.join(d, "sq", "riders.png")
        with open(png, "rb") as f:
            head = f.read(8)
        check(head == b"\x89PNG\r\n\x1a\n" and os.path.getsize(png) > 10000,
              "the riders chart of a compare plan is a PNG of more than 10 kB (%d bytes)" % os.path.getsize(png))
    # The exact rank-sum test against counts done by hand: of the 20 splits of six values into
    # threes, only the observed one and its mirror are as extreme as [1, 2, 3] against [4, 5, 6].
    check(abs(rank_sum_p([1, 2, 3], [4, 5, 6]) - 0.1) < 1e-12, "rank-sum p of fully separated threes is 2/20")
    check(rank_sum_p([1, 4, 5], [2, 3, 6]) == 1.0,
          "rank-sum p is 1 where the rank sum is as near its mean as any split's (10 against 10.5)")
    check(abs(rank_sum_p([1.0, 2.0, 2.0], [2.0, 3.0]) - 0.6) < 1e-12,
          "rank-sum p with ties uses mean ranks (6 of 10 splits as extreme)")
    print("%d failed" % len(failures))
    sys.exit(1 if failures else 0)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("action", choices=["run", "time", "report", "tables", "noise", "selftest"])
    p.add_argument("--members", default="8", help="noise: members of the largest pool (default 8)")
    p.add_argument("--revolutions", default="2", help="noise: revolutions of each member (default 2)")
    p.add_argument("--init-set", action="append", default=[], metavar="KEY=VALUE",
                   help="noise: a case key for the init of the start (repeatable), e.g. blade.edge_length_m=0.00025")
    p.add_argument("--steps", default="10000", help="time: steps per timing run (default 10000)")
    p.add_argument("--plan", choices=sorted(PLANS), default="mini")
    p.add_argument("--dir", default=None, help="output folder (default checkpoints/study-PLAN)")
    p.add_argument("--threads", default="1", help="threads of every init and step (default 1)")
    p.add_argument("--only", default="", help="comma-separated run names (the reference always runs)")
    p.add_argument("--no-reference", action="store_true",
                   help="run: leave the reference out (running elsewhere); ensembles flow, then wait for it")
    p.add_argument("--results", default=None,
                   help="tables: the results JSON (default docs/results/study-PLAN.json)")
    args = p.parse_args()
    args.dir_given = args.dir is not None
    if args.dir is None:
        args.dir = os.path.join(ROOT, "checkpoints", "study-" + args.plan)
    os.chdir(ROOT)
    {"run": cmd_run, "time": cmd_time, "report": cmd_report, "tables": cmd_tables,
     "noise": cmd_noise, "selftest": cmd_selftest}[args.action](args)


if __name__ == "__main__":
    main()
