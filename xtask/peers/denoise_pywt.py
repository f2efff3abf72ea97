"""Peer timing: PyWavelets doing what imu_wavelet::denoise does (wavedec, universal soft
threshold from median(|d1|)/0.6745 on every detail level, waverec), db4, 6 levels,
symmetric mode, on the same signal as crates/imu-wavelet/benches/denoise.rs.

Run: python3 xtask/peers/denoise_pywt.py [N] [REPEATS] [IN.f64 OUT.f64]   (numpy, PyWavelets)
Prints the median and min wall time of REPEATS runs. With IN.f64 (little-endian f64, as
`cargo xtask peers` writes it) the signal is read from there instead, and the denoised
signal is written to OUT.f64 so that it can be compared with ours.
"""
import statistics
import sys
import time

import numpy as np
import pywt


def signal(n):
    # A slow sine plus uniform noise, like the Rust benchmark's (whose LCG values differ;
    # the timing does not depend on the values).
    rng = np.random.default_rng(1)
    i = np.arange(n)
    return 9.8 + np.sin(i * 1e-3) * 0.1 + (rng.random(n) - 0.5) * 0.05


def denoise(x):
    coeffs = pywt.wavedec(x, "db4", mode="symmetric", level=6)
    sigma = np.median(np.abs(coeffs[-1])) / 0.6744897501960817
    t = sigma * np.sqrt(2 * np.log(len(x)))
    coeffs[1:] = [pywt.threshold(c, t, mode="soft") for c in coeffs[1:]]
    return pywt.waverec(coeffs, "db4", mode="symmetric")[: len(x)]


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10_000_000
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    x = np.fromfile(sys.argv[3], dtype="<f8") if len(sys.argv) > 4 else signal(n)
    n = len(x)
    y = denoise(x)  # warm up
    if len(sys.argv) > 4:
        y.astype("<f8").tofile(sys.argv[4])
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        denoise(x)
        times.append(time.perf_counter() - t0)
    print(f"pywt {pywt.__version__} numpy {np.__version__} N={n}: median {statistics.median(times)*1e3:.1f} ms, min {min(times)*1e3:.1f} ms over {reps}")


if __name__ == "__main__":
    main()
