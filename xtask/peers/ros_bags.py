"""The peer of imu-calib's ROS bag readers: the `rosbags` package (pure Python, reads bags
without ROS), used by `cargo xtask peers-ros`.

    ros_bags.py write DIR N     write N sensor_msgs/Imu messages at 200 Hz of a still IMU
                                as DIR/imu.bag (ROS 1), DIR/imu_db3/ and DIR/imu_mcap/ (ROS 2)
    ros_bags.py read PATH REPS  read every Imu message of PATH into arrays, REPS times;
                                prints "messages N median MS ms"
    ros_bags.py read-mcap PATH REPS
                                the same with MCAP's own reader (Foxglove's `mcap` package
                                and its ROS 2 decoder, `mcap-ros2-support`) on an MCAP file
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_typestore

RATE = 200.0


def messages(ts, n):
    Imu = ts.types["sensor_msgs/msg/Imu"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Quat = ts.types["geometry_msgs/msg/Quaternion"]
    Vec = ts.types["geometry_msgs/msg/Vector3"]
    rng = np.random.default_rng(7)
    a = rng.normal(0, 0.01, (n, 3)) + [0.05, -0.02, 9.81]
    w = rng.normal(0, 0.002, (n, 3)) + [0.001, -0.002, 0.003]
    cov = np.zeros(9)
    seq = "seq" in Header.__dataclass_fields__
    for i in range(n):
        t = 1_700_000_000_000_000_000 + int(i * 1e9 / RATE)
        h = dict(stamp=Time(sec=t // 10**9, nanosec=t % 10**9), frame_id="imu")
        if seq:
            h["seq"] = i
        yield t, Imu(
            header=Header(**h),
            orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=cov,
            angular_velocity=Vec(x=w[i, 0], y=w[i, 1], z=w[i, 2]),
            angular_velocity_covariance=cov,
            linear_acceleration=Vec(x=a[i, 0], y=a[i, 1], z=a[i, 2]),
            linear_acceleration_covariance=cov,
        )


def write(out, n):
    out.mkdir(parents=True, exist_ok=True)
    ts1 = get_typestore(Stores.ROS1_NOETIC)
    (out / "imu.bag").unlink(missing_ok=True)
    with Writer1(out / "imu.bag") as w:
        c = w.add_connection("/imu0", "sensor_msgs/msg/Imu", typestore=ts1)
        for t, m in messages(ts1, n):
            w.write(c, t, ts1.serialize_ros1(m, "sensor_msgs/msg/Imu"))
    ts2 = get_typestore(Stores.ROS2_HUMBLE)
    for name, plugin in [("imu_db3", StoragePlugin.SQLITE3), ("imu_mcap", StoragePlugin.MCAP)]:
        import shutil

        shutil.rmtree(out / name, ignore_errors=True)
        with Writer2(out / name, version=9, storage_plugin=plugin) as w:
            c = w.add_connection("/imu0", "sensor_msgs/msg/Imu", typestore=ts2)
            for t, m in messages(ts2, n):
                w.write(c, t, ts2.serialize_cdr(m, "sensor_msgs/msg/Imu"))


def read(path):
    default = get_typestore(Stores.ROS2_HUMBLE)
    with AnyReader([Path(path)], default_typestore=default) as r:
        conns = [c for c in r.connections if c.msgtype == "sensor_msgs/msg/Imu"]
        t, a, w = [], [], []
        for conn, _, raw in r.messages(connections=conns):
            m = r.deserialize(raw, conn.msgtype)
            t.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)
            la, av = m.linear_acceleration, m.angular_velocity
            a.append((la.x, la.y, la.z))
            w.append((av.x, av.y, av.z))
    return np.array(t), np.array(a), np.array(w)


def read_mcap(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    t, a, w = [], [], []
    with open(path, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, _channel, _message, m in r.iter_decoded_messages(topics=["/imu0"]):
            t.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)
            la, av = m.linear_acceleration, m.angular_velocity
            a.append((la.x, la.y, la.z))
            w.append((av.x, av.y, av.z))
    return np.array(t), np.array(a), np.array(w)


def main():
    if sys.argv[1] == "write":
        write(Path(sys.argv[2]), int(sys.argv[3]))
    else:
        times = []
        reader = read_mcap if sys.argv[1] == "read-mcap" else read
        for _ in range(int(sys.argv[3])):
            start = time.perf_counter()
            t, _, _ = reader(sys.argv[2])
            times.append((time.perf_counter() - start) * 1e3)
        print(f"messages {len(t)} median {statistics.median(times):.1f} ms")


if __name__ == "__main__":
    main()
