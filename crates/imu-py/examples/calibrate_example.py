"""Calibrate the shipped example log from Python, print the table, plot the residuals.

    pip install ./crates/imu-py        # from the repository's root
    python crates/imu-py/examples/calibrate_example.py [LOG]

The plot needs matplotlib (it is skipped, and said so, without it).
"""

import pathlib
import sys

import numpy as np

import imu_calib

ROOT = pathlib.Path(__file__).resolve().parents[3]


def main() -> None:
    log = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "fixtures" / "example.sqlite")
    report = imu_calib.calibrate_log(log, sensor="accel", method="all", input="all")
    print(f"{report['recording']}: {len(report['poses'])} poses, reference "
          f"{report['reference_magnitude']:.6f} m/s^2 ({report['reference_source']})")
    fits = [f for f in report["fits"] if "parameters" in f]
    names = list(fits[0]["parameters"])
    print(f"{'parameter':<10}" + "".join(f"{f['method'] + '/' + f['input']:>24}" for f in fits))
    for n in names:
        print(f"{n:<10}" + "".join(f"{f['parameters'][n]:>12.6f} ± {f['std'][n]:<9.2e}" for f in fits))
    print(f"{'sigma0':<10}" + "".join(f"{f['sigma0']:>24.4f}" for f in fits))

    # Residuals |corrected| - g of every sample of the still poses, for MP on pose means.
    best = imu_calib.device_file(report)
    data = imu_calib.read_log(log)["streams"]["accelerometer"]
    t, values = data["t"], data["values"]
    still = np.zeros(len(t), bool)
    for p in report["poses"]:
        still |= (t >= p["start_s"] * 1e9) & (t <= p["end_s"] * 1e9)
    corrected = imu_calib.apply(best, values[still])
    residuals = np.linalg.norm(corrected, axis=1) - report["reference_magnitude"]
    print(f"MP/MD residuals over {still.sum()} still samples: RMS {np.sqrt(np.mean(residuals**2)):.4e} m/s^2")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    plt.hist(residuals, bins=60)
    plt.xlabel("|corrected| - g (m/s^2)")
    plt.ylabel("samples")
    plt.title("MP on pose means: residuals of the still samples")
    out = pathlib.Path("residuals.png")
    if out.exists():
        print(f"{out} exists: not replaced")
        return
    plt.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
