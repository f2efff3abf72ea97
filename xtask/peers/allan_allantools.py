"""Peer timing: allantools.oadev (octave taus, rate data) on 3.6e6 samples (10 h at 100 Hz),
one axis, as crates/imu-allan/benches/adev.rs.

Run: python3 xtask/peers/allan_allantools.py [REPEATS] [IN.f64 OUT.json]   (numpy, allantools)
With IN.f64 (little-endian f64, as `cargo xtask peers` writes it) the samples are read from
there, and taus and adev are written to OUT.json so that they can be compared with ours.
"""
import json
import statistics
import sys
import time

import allantools
import numpy as np

reps = int(sys.argv[1]) if len(sys.argv) > 1 else 5
if len(sys.argv) > 3:
    y = np.fromfile(sys.argv[2], dtype="<f8")
else:
    y = np.random.default_rng(1).random(3_600_000) - 0.5
times = []
for _ in range(reps):
    t0 = time.perf_counter()
    taus, adev, _, _ = allantools.oadev(y, rate=100.0, data_type="freq", taus="octave")
    times.append(time.perf_counter() - t0)
if len(sys.argv) > 3:
    json.dump({"tau": list(map(float, taus)), "adev": list(map(float, adev))}, open(sys.argv[3], "w"))
print(f"allantools {allantools.__version__}: median {statistics.median(times)*1e3:.0f} ms, min {min(times)*1e3:.0f} ms over {reps}")
