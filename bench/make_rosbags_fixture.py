"""Writes crates/io/tests/data/rosbags_{lz4,bz2}.bag with the independent `rosbags` library
(pure Python bag writer, python-lz4 / bz2 compression), so the Rust reader is checked against a
bag it did not write.  Setup:  python3 -m venv /tmp/venv && /tmp/venv/bin/pip install rosbags lz4
Usage: /tmp/venv/bin/python bench/make_rosbags_fixture.py"""
import math
from pathlib import Path

from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

ts = get_typestore(Stores.ROS1_NOETIC)
T = ts.types
Time = T['builtin_interfaces/msg/Time']
Header = T['std_msgs/msg/Header']


def scan(i):
    stamp = Time(sec=1000 + i, nanosec=250_000_000)
    ranges = [float(0.5 + 0.25 * ((i + k) % 7)) for k in range(11)]
    import numpy as np
    return T['sensor_msgs/msg/LaserScan'](
        header=Header(seq=i, stamp=stamp, frame_id='laser'),
        angle_min=-math.pi / 2, angle_max=math.pi / 2, angle_increment=math.pi / 10,
        time_increment=0.001, scan_time=0.1, range_min=0.1, range_max=30.0,
        ranges=np.array(ranges, dtype=np.float32), intensities=np.array([], dtype=np.float32))


def odom(i):
    import numpy as np
    P, Q = T['geometry_msgs/msg/Point'], T['geometry_msgs/msg/Quaternion']
    yaw = 0.1 * i
    pose = T['geometry_msgs/msg/PoseWithCovariance'](
        pose=T['geometry_msgs/msg/Pose'](position=P(x=float(i), y=-0.5 * i, z=0.0),
                                         orientation=Q(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))),
        covariance=np.zeros(36))
    V = T['geometry_msgs/msg/Vector3']
    twist = T['geometry_msgs/msg/TwistWithCovariance'](
        twist=T['geometry_msgs/msg/Twist'](linear=V(x=0.5, y=0.0, z=0.0), angular=V(x=0.0, y=0.0, z=0.1)),
        covariance=np.zeros(36))
    return T['nav_msgs/msg/Odometry'](header=Header(seq=i, stamp=Time(sec=1000 + i, nanosec=0), frame_id='odom'),
                                      child_frame_id='base_link', pose=pose, twist=twist)


out = Path(__file__).resolve().parent.parent / 'crates/io/tests/data'
out.mkdir(parents=True, exist_ok=True)
for name, fmt in [('lz4', Writer.CompressionFormat.LZ4), ('bz2', Writer.CompressionFormat.BZ2)]:
    path = out / f'rosbags_{name}.bag'
    path.unlink(missing_ok=True)
    w = Writer(path)
    w.set_compression(fmt)
    w.open()
    cs = w.add_connection('/scan', 'sensor_msgs/msg/LaserScan', typestore=ts)
    co = w.add_connection('/odom', 'nav_msgs/msg/Odometry', typestore=ts)
    for i in range(20):
        w.write(co, (1000 + i) * 10**9, ts.serialize_ros1(odom(i), 'nav_msgs/msg/Odometry'))
        w.write(cs, (1000 + i) * 10**9 + 250_000_000, ts.serialize_ros1(scan(i), 'sensor_msgs/msg/LaserScan'))
    w.close()
    print(path, path.stat().st_size)
