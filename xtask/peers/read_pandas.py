"""Peer timing: pandas.read_csv (C engine) reading a text log of t,ax,ay,az into a frame,
the work `imu_io_oars::read_log` does on the same file (which also checks and cleans the
rows).

Run: python3 xtask/peers/read_pandas.py FILE [REPEATS]   (pandas)
Prints the median and min wall time of REPEATS reads and the rows read.
"""
import statistics
import sys
import time

import pandas as pd


def main():
    path = sys.argv[1]
    reps = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    times, rows = [], 0
    for _ in range(reps):
        t0 = time.perf_counter()
        frame = pd.read_csv(path, engine="c")
        times.append(time.perf_counter() - t0)
        rows = len(frame)
        del frame
    print(
        f"pandas {pd.__version__} rows={rows}: median {statistics.median(times) * 1e3:.1f} ms, "
        f"min {min(times) * 1e3:.1f} ms over {reps}"
    )


if __name__ == "__main__":
    main()
