#!/usr/bin/env python3
"""Writes doa_bench.py's dataset (.npz) as raw files for the Rust example doa_peer:
PREFIX.txt (line 1: trials channels samples fs; line 2: the mics' x; line 3: their y, m;
then each trial's f0, Hz) and PREFIX.f32 (windows, little-endian f32, [trial][channel][sample])."""
import sys
import numpy as np

ds = np.load(sys.argv[1])
w = ds["windows"].astype("<f4")
t, m, n = w.shape
mics = ds["mics_xy_m"]
with open(sys.argv[2] + ".txt", "w") as fh:
    fh.write(f"{t} {m} {n} {float(ds['fs'])} {float(ds['c_model'])}\n")
    fh.write(" ".join(repr(float(v)) for v in mics[0]) + "\n")
    fh.write(" ".join(repr(float(v)) for v in mics[1]) + "\n")
    for f in ds["f0_hz"]:
        fh.write(f"{float(f)}\n")
w.tofile(sys.argv[2] + ".f32")
print(f"{t} windows of {m} x {n}", file=sys.stderr)
