"""CPU per 10 s of `imu-calib plan --follow -` fed a 100 Hz recording in real time.

A device held in a new attitude every 13 s (10 s still, 3 s turning), as
`t,ax,ay,az,gx,gy,gz` lines written to the command's standard input in bursts of ten
(every 0.1 s); the command's user + system CPU (from /proc) is sampled every 10 s.

    python3 xtask/measure/follow_cpu.py BINARY SECONDS

Prints one line per 10 s window: the window's end (s) and the CPU it took (s).
"""

import math
import os
import random
import subprocess
import sys
import time

# The six faces and six edges of a cube (enough distinct poses for any model).
FACES = [(0, 0, 1), (0, 1, 0), (1, 0, 0), (0, 0, -1), (0, -1, 0), (-1, 0, 0),
         (1, 1, 0), (0, 1, 1), (1, 0, 1), (-1, 0, -1), (0, -1, -1), (-1, -1, 0)]
RATE_HZ = 100
CYCLE_S = 13.0


def cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def line(i: int, rng: random.Random) -> str:
    t = i / RATE_HZ
    k = int(t // CYCLE_S)
    local = t - k * CYCLE_S
    a, b = FACES[k % len(FACES)], FACES[(k + 1) % len(FACES)]
    if local < 10.0:
        n = math.sqrt(sum(x * x for x in a))
        up, rate = [x / n for x in a], 0.0
    else:
        f = (local - 10.0) / 3.0
        v = [x * (1 - f) + y * f for x, y in zip(a, b)]
        n = math.sqrt(sum(x * x for x in v)) or 1.0
        up, rate = [x / n for x in v], 0.6
    acc = [9.81 * u + rng.gauss(0, 0.01) for u in up]
    gyro = [rate + rng.gauss(0, 0.002), rng.gauss(0, 0.002), rng.gauss(0, 0.002)]
    return f"{t:.2f}," + ",".join(f"{x:.5f}" for x in acc) + "," + ",".join(
        f"{x:.6f}" for x in gyro
    )


def main() -> None:
    binary, seconds = sys.argv[1], float(sys.argv[2])
    rng = random.Random(7)
    proc = subprocess.Popen(
        [binary, "plan", "--follow", "-", "--columns", "t,ax,ay,az,gx,gy,gz",
         "--gravity", "9.81", "-q",
         "--target-std", "bias=1e-9,scale=1e-9,misalignment=1e-9"],
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
    )
    assert proc.stdin is not None
    start = time.monotonic()
    i, last_cpu, window = 0, 0.0, 1
    while i < seconds * RATE_HZ:
        burst = "".join(line(i + j, rng) + "\n" for j in range(10))
        proc.stdin.write(burst)
        proc.stdin.flush()
        i += 10
        due = start + i / RATE_HZ
        time.sleep(max(0.0, due - time.monotonic()))
        if i % (10 * RATE_HZ) == 0:
            now = cpu_s(proc.pid)
            print(f"{window * 10} {now - last_cpu:.3f}", flush=True)
            last_cpu, window = now, window + 1
    proc.stdin.close()
    proc.wait()


if __name__ == "__main__":
    main()
