"""Python against Rust and the pure-Python peers, timed in one run on the same data:
imu_calib.calibrate on 1e6 raw samples from numpy against the Rust call
(`imu_calibrate::calibrate`, the `time_calibrate` example) on the same samples;
imu_calib.denoise against PyWavelets; imu_calib.allan against allantools. Medians.

    pip install ./crates/imu-py PyWavelets allantools
    python crates/imu-py/bench/bench.py [RUNS]

Prints the markdown table of docs/benchmarks.md's Python section.
"""

import json
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import imu_calib

ROOT = pathlib.Path(__file__).resolve().parents[3]
RUNS = int(sys.argv[1]) if len(sys.argv) > 1 else 5


def median_ms(f, runs=RUNS):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        f()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def session(n_target=1_000_000, seed=1):
    """A phone in 26 attitudes (faces, edges, corners), 100 Hz, about n_target samples."""
    rng = np.random.default_rng(seed)
    dirs = np.array([[a, b, c] for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1) if (a, b, c) != (0, 0, 0)], float)
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    turn = 200
    still = n_target // len(dirs) - turn
    m = np.array([[0.9816, 0, 0], [0.0014, 0.9793, 0], [0.0150, -0.0239, 0.9917]])
    b = np.array([0.0695, 0.0338, 0.0078])
    parts = []
    for k, d in enumerate(dirs):
        parts.append(np.repeat(d[None], still, 0))
        nxt = dirs[(k + 1) % len(dirs)]
        u = np.linspace(0, 1, turn)[:, None]
        p = d * (1 - u) + nxt * u + np.array([0.3, 0.2, 0.1]) * u * (1 - u)
        parts.append(p / np.linalg.norm(p, axis=1, keepdims=True))
    true = np.concatenate(parts) * 9.80665
    raw = true @ m.T + b + rng.normal(0, 0.01, true.shape)
    t = np.arange(len(raw), dtype=np.int64) * 10_000_000
    return t, np.ascontiguousarray(raw)


def main():
    t, raw = session()
    n = len(t)
    rows = []
    # calibrate: Python against Rust on the same samples.
    py_ms = median_ms(lambda: imu_calib.calibrate(t, raw, input="rd", gravity=9.80665))
    with tempfile.TemporaryDirectory() as d:
        data = pathlib.Path(d) / "session.bin"
        with open(data, "wb") as f:
            f.write(np.uint64(n).tobytes())
            f.write(t.astype("<i8").tobytes())
            f.write(raw.astype("<f8").tobytes())
        out = subprocess.run(
            ["cargo", "run", "--release", "-q", "-p", "imu-calibrate", "--example", "time_calibrate", "--", str(data), str(RUNS)],
            cwd=ROOT, check=True, capture_output=True, text=True,
        ).stdout
    rust = json.loads(out)
    rows.append((f"calibrate, MP on RD, {n:,} samples (26 poses)", py_ms, "Rust `imu_calibrate::calibrate`", rust["median_ms"]))
    # denoise and Allan against their Python references.
    x = raw[:, 0].copy()
    try:
        import pywt

        def pywt_denoise():
            c = pywt.wavedec(x, "db4", "symmetric", level=6)
            s = np.median(np.abs(c[-1])) / 0.6744897501960817
            thr = s * np.sqrt(2 * np.log(len(x)))
            return pywt.waverec([c[0]] + [pywt.threshold(v, thr, "soft") for v in c[1:]], "db4", "symmetric")

        rows.append((f"denoise db4 level 6, {n:,} samples", median_ms(lambda: imu_calib.denoise(x, level=6)), f"PyWavelets {pywt.__version__}", median_ms(pywt_denoise)))
    except ImportError:
        pass
    try:
        import allantools

        rows.append((f"Allan deviation, octave taus, {n:,} samples", median_ms(lambda: imu_calib.allan(x, 100.0)), f"allantools {allantools.__version__}", median_ms(lambda: allantools.oadev(x, rate=100.0, data_type="freq", taus="octave"))))
    except ImportError:
        pass
    print(f"Python {platform.python_version()}, numpy {np.__version__}, imu_calib {imu_calib.__version__}; medians of {RUNS} runs\n")
    print("| call | imu_calib from Python | peer | peer | ratio (peer / ours) |")
    print("|---|---|---|---|---|")
    for what, ours, peer, theirs in rows:
        print(f"| {what} | {ours:.1f} ms | {peer} | {theirs:.1f} ms | {theirs / ours:.2f} |")


if __name__ == "__main__":
    main()
