"""Converts one ROS 1 bag to a rosbag2 directory with the `rosbags` library (its ROS1 reader, its
ROS1 -> CDR message converter and its rosbag2 writer), keeping the bag's file order.

`rosbags-convert` writes the messages in record-time order (its reader merges the connections'
indexes by time); slamcorr's readers keep a bag's file order (the intel bag's 631 backward scan
steps are the original log's), so the SLAM on a `rosbags-convert` bag differs from the SLAM on
its source. This script writes the same messages, converted by the same rosbags functions, in
the order of the source's chunks and records.

Usage: python ros2_fixtures.py SRC.bag DST_DIR mcap|mcap-zstd|sqlite3   (run by ros2_fixtures.sh)
"""
import heapq
import sys
from pathlib import Path

from rosbags.convert.converter import create_connections_converters
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

src, dst, style = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3]
writer = Writer(dst, version=9, storage_plugin=StoragePlugin.SQLITE3 if style == 'sqlite3' else StoragePlugin.MCAP)
if style == 'mcap-zstd':
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)

with AnyReader([src]) as reader, writer:
    (bag,) = reader.readers
    connections = list(bag.connections)
    connmap, convmap = create_connections_converters(connections, None, reader, writer)
    # Reader.messages() walks heapq.merge of these index lists; the same merge gives each
    # message its chunk position and offset inside the chunk.
    entries = heapq.merge(*[bag.indexes[c.id] for c in connections])
    messages = []
    for entry, (conn, timestamp, data) in zip(entries, bag.messages(connections=connections), strict=True):
        assert entry.time == timestamp
        messages.append(((entry.chunk_pos, entry.offset), conn, timestamp, data))
    messages.sort(key=lambda m: m[0])
    for _, conn, timestamp, data in messages:
        writer.write(connmap[(conn.id, conn.owner)], timestamp, convmap[conn.msgtype](data))
