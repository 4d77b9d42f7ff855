#!/usr/bin/python3
"""Prints the wear coefficient of a checkpoint as the --set that gives it to a new init:
wear.alpha_m3_per_W=... under the per-area law (checkpoint format 7), else wear.alpha_m_per_W=...
(the sweep's `start: init` branches share the lifespan's coefficient)."""
import sys

import h5py

with h5py.File(sys.argv[1], "r") as f:
    per_area = float(f["/wear/alpha_m3_per_W"][()]) if "/wear/alpha_m3_per_W" in f else 0.0
    if per_area > 0:
        print("wear.alpha_m3_per_W=%r" % per_area)
    else:
        print("wear.alpha_m_per_W=%r" % float(f["/wear/alpha_m_per_W"][()]))
