"""Peer: imucal's Ferraris calibration (Ferraris 1995, imucal.FerrarisCalibration) on the same
six-face session our SPS fits. Prints JSON: the accelerometer's M = K_a R_a (raw = M a + b),
b_a, the gyroscope's K_g R_g and b_g, and the median time of REPEATS runs.

Run: python3 xtask/peers/ferraris_imucal.py SESSION.json REPEATS   (numpy, imucal)
SESSION.json (written by `cargo xtask peers`): {"gravity": g, "rate_hz": f,
  "acc": {"x_p": [[x, y, z], ...], "x_a": ..., ...}, "gyr": {same keys, deg/s},
  "acc_rot": {"x": [[...]], "y": ..., "z": ...}, "gyr_rot": {same, deg/s}}.
"""
import json
import statistics
import sys
import time

import numpy as np
import imucal
from imucal import FerrarisCalibration
from imucal.ferraris_calibration import FerrarisSignalRegions


def main():
    d = json.load(open(sys.argv[1]))
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    regions = {}
    for face in ["x_p", "x_a", "y_p", "y_a", "z_p", "z_a"]:
        regions[f"acc_{face}"] = np.array(d["acc"][face])
        regions[f"gyr_{face}"] = np.array(d["gyr"][face])
    for axis in "xyz":
        regions[f"acc_{axis}_rot"] = np.array(d["acc_rot"][axis])
        regions[f"gyr_{axis}_rot"] = np.array(d["gyr_rot"][axis])
    sr = FerrarisSignalRegions(**regions)
    cal = FerrarisCalibration(grav=d["gravity"], expected_angle=-360)
    times = []
    info = None
    for _ in range(reps):
        t0 = time.perf_counter()
        info = cal.compute(sr, d["rate_hz"], from_acc_unit="m/s^2", from_gyr_unit="deg/s")
        times.append(time.perf_counter() - t0)
    out = {
        "version": imucal.__version__ if hasattr(imucal, "__version__") else "?",
        "acc_m": (info.K_a @ info.R_a).tolist(),
        "acc_b": np.asarray(info.b_a).tolist(),
        "gyr_m": (info.K_g @ info.R_g).tolist(),
        "gyr_b": np.asarray(info.b_g).tolist(),
        "median_s": statistics.median(times),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
