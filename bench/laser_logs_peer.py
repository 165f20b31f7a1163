#!/usr/bin/env python3
# Peer: the Python rosbags reader on the same bags (all messages read, /scan and /odom deserialized).
import sys, time, struct
from pathlib import Path
from rosbags.rosbag1 import Reader
from rosbags.typesys import Stores, get_typestore
ts = get_typestore(Stores.ROS1_NOETIC)
for name in ['intel', 'aces', 'fr079', 'mit-csail']:
    p = str(Path(__file__).resolve().parent.parent.parent / 'shared/data/freiburg/bags' / f'{name}.orig.bag')
    runs = []
    for _ in range(3):
        t0 = time.perf_counter(); n = 0
        with Reader(p) as r:
            for c, t, raw in r.messages():
                if c.topic in ('/scan', '/odom'):
                    ts.deserialize_ros1(raw, c.msgtype); n += 1
        runs.append(time.perf_counter() - t0)
    # uncompressed chunk bytes
    with open(p, 'rb') as f: b = f.read()
    total = 0; pos = 13
    while pos < len(b):
        hl, = struct.unpack_from('<I', b, pos); h = b[pos+4:pos+4+hl]; dl, = struct.unpack_from('<I', b, pos+4+hl)
        i = 0; fields = {}
        while i < len(h):
            fl, = struct.unpack_from('<I', h, i); k, v = h[i+4:i+4+fl].split(b'=', 1); fields[k] = v; i += 4 + fl
        if fields.get(b'op') == b'\x05': total += struct.unpack('<I', fields[b'size'])[0]
        pos += 8 + hl + dl
    runs.sort(); print(name, n, 'median %.3f s' % runs[1], 'uncompressed MB %.1f' % (total / 1e6))
