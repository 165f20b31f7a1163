"""Writes a KITTI raw drive's Velodyne sweeps as a ROS 2 bag with the `rosbags` library: each
`velodyne_points/data/*.bin` (float32 x y z reflectance) becomes a `sensor_msgs/msg/PointCloud2`
on `/velodyne_points` (height 1, fields x y z intensity as FLOAT32 at offsets 0 4 8 12,
point_step 16, little-endian, frame `velo_link`), stamped (header and bag time) with the sweep's
start, `velodyne_points/timestamps_start.txt`, as the KITTI raw reader stamps it. OXTS packets are
not written: slamcorr reads them as ground truth, not as a topic.

Usage: python ros2_kitti.py DRIVE_DIR DST_DIR kitti-mcap|kitti-sqlite3   (run by ros2_fixtures.sh)
"""
import calendar
import sys
import time
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

src, dst, style = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
store = get_typestore(Stores.ROS2_HUMBLE)
PointCloud2 = store.types['sensor_msgs/msg/PointCloud2']
PointField = store.types['sensor_msgs/msg/PointField']
Header = store.types['std_msgs/msg/Header']
Time = store.types['builtin_interfaces/msg/Time']


def stamp(line):
    """KITTI `YYYY-MM-DD hh:mm:ss.fffffffff` (UTC) as (sec, nanosec)."""
    day, clock = line.split()
    hms, frac = clock.split('.')
    sec = calendar.timegm(time.strptime(f'{day} {hms}', '%Y-%m-%d %H:%M:%S'))
    return sec, int(frac.ljust(9, '0')[:9])


velo = src / 'velodyne_points'
sweeps = sorted((velo / 'data').glob('*.bin'))
stamps = [stamp(l) for l in (velo / 'timestamps_start.txt').read_text().splitlines() if l.strip()]
assert sweeps and len(stamps) >= len(sweeps), (len(sweeps), len(stamps))
fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
          for i, n in enumerate(['x', 'y', 'z', 'intensity'])]
plugin = StoragePlugin.SQLITE3 if style == 'kitti-sqlite3' else StoragePlugin.MCAP
with Writer(dst, version=9, storage_plugin=plugin) as writer:
    conn = writer.add_connection('/velodyne_points', PointCloud2.__msgtype__, typestore=store)
    for path, (sec, nanosec) in zip(sweeps, stamps):
        data = np.fromfile(path, dtype=np.uint8)
        assert data.size % 16 == 0, path
        n = data.size // 16
        msg = PointCloud2(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id='velo_link'),
                          height=1, width=n, fields=fields, is_bigendian=False, point_step=16,
                          row_step=16 * n, data=data, is_dense=True)
        writer.write(conn, sec * 10**9 + nanosec, store.serialize_cdr(msg, PointCloud2.__msgtype__))
