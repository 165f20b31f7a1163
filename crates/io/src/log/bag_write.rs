//! A ROS1 bag 2.0 writer for [`LogRecord`]s (`/scan` as `sensor_msgs/LaserScan`, `/odom` as
//! `nav_msgs/Odometry`, `/ground_truth` as `nav_msgs/Odometry`), with `none`, `bz2` or `lz4`
//! chunks and the full index (index data after each chunk, connections and chunk infos at
//! `index_pos`), the layout `rosbag` writes. Used for tests, fuzz seeds and conversions.
//!
//! The connection records carry the type and md5sum but an empty `message_definition`, so tools
//! that decode by definition (rospy's dynamic messages) need the type from elsewhere.

use super::bag::{Compression, MAGIC};
use super::record::LogRecord;
use super::ros_msg::{self, MsgKind};
use crate::Result;
use std::io::Write;
use std::path::Path;

fn field(out: &mut Vec<u8>, name: &str, value: &[u8]) {
    out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
    out.extend_from_slice(name.as_bytes());
    out.push(b'=');
    out.extend_from_slice(value);
}

fn record(out: &mut Vec<u8>, header: &[(&str, &[u8])], data: &[u8]) {
    let mut h = Vec::new();
    for (n, v) in header {
        field(&mut h, n, v);
    }
    out.extend_from_slice(&(h.len() as u32).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

fn time_bytes(stamp_s: f64) -> [u8; 8] {
    let (sec, nsec) = ros_msg::split_stamp(stamp_s);
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&sec.to_le_bytes());
    b[4..].copy_from_slice(&nsec.to_le_bytes());
    b
}

const TOPICS: [(&str, MsgKind); 3] =
    [("/scan", MsgKind::LaserScan), ("/odom", MsgKind::Odometry), ("/ground_truth", MsgKind::Odometry)];

fn connection(out: &mut Vec<u8>, conn: u32) {
    let (topic, kind) = TOPICS[conn as usize];
    let mut data = Vec::new();
    field(&mut data, "topic", topic.as_bytes());
    field(&mut data, "type", kind.type_name().as_bytes());
    field(&mut data, "md5sum", kind.md5sum().as_bytes());
    field(&mut data, "message_definition", b"");
    record(out, &[("op", &[0x07]), ("conn", &conn.to_le_bytes()), ("topic", topic.as_bytes())], &data);
}

fn compress(compression: Compression, raw: &[u8]) -> std::io::Result<Vec<u8>> {
    Ok(match compression {
        Compression::None => raw.to_vec(),
        Compression::Bz2 => {
            let mut e = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::best());
            e.write_all(raw)?;
            e.finish()?
        }
        Compression::Lz4 => {
            let mut e = lz4_flex::frame::FrameEncoder::new(Vec::new());
            e.write_all(raw)?;
            e.finish().map_err(std::io::Error::other)?
        }
    })
}

/// Encodes records as a bag, `messages_per_chunk` messages a chunk.
pub fn encode_bag(
    records: &[LogRecord],
    compression: Compression,
    messages_per_chunk: usize,
) -> std::io::Result<Vec<u8>> {
    assert!(messages_per_chunk > 0, "messages_per_chunk must be positive");
    let mut out = MAGIC.to_vec();
    let header_at = out.len();
    out.resize(header_at + 4096, 0); // the bag header record, written last
    let mut seen = [false; 3];
    let mut chunk_infos = Vec::new();
    let mut seq = [0u32; 3];
    for batch in records.chunks(messages_per_chunk) {
        let mut raw = Vec::new();
        let mut index: [Vec<(f64, u32)>; 3] = Default::default();
        for r in batch {
            let (conn, bytes) = match r {
                LogRecord::Scan(s) => (0, ros_msg::encode_laser_scan(s, seq[0], "laser")),
                LogRecord::Odometry(o) => (1, ros_msg::encode_odometry(o, seq[1], "odom", "base_link")),
                LogRecord::GroundTruth(g) => {
                    let o = slamcorr_geom::Odometry {
                        stamp_s: g.stamp_s,
                        odom_from_robot: g.world_from_robot,
                        linear_mps: None,
                        angular_radps: None,
                    };
                    (2, ros_msg::encode_odometry(&o, seq[2], "world", "base_link"))
                }
            };
            seq[conn] += 1;
            if !seen[conn] {
                seen[conn] = true;
                connection(&mut raw, conn as u32);
            }
            index[conn].push((r.stamp_s(), raw.len() as u32));
            record(
                &mut raw,
                &[("op", &[0x02]), ("conn", &(conn as u32).to_le_bytes()), ("time", &time_bytes(r.stamp_s()))],
                &bytes,
            );
        }
        let chunk_pos = (out.len()) as u64;
        let data = compress(compression, &raw)?;
        record(
            &mut out,
            &[
                ("op", &[0x05]),
                ("compression", compression.name().as_bytes()),
                ("size", &(raw.len() as u32).to_le_bytes()),
            ],
            &data,
        );
        let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut counts = Vec::new();
        for (conn, entries) in index.iter().enumerate().filter(|(_, e)| !e.is_empty()) {
            let mut d = Vec::new();
            for (t, off) in entries {
                d.extend_from_slice(&time_bytes(*t));
                d.extend_from_slice(&off.to_le_bytes());
                (t0, t1) = (t0.min(*t), t1.max(*t));
            }
            let c = conn as u32;
            record(
                &mut out,
                &[
                    ("op", &[0x04]),
                    ("ver", &1u32.to_le_bytes()),
                    ("conn", &c.to_le_bytes()),
                    ("count", &(entries.len() as u32).to_le_bytes()),
                ],
                &d,
            );
            counts.push((c, entries.len() as u32));
        }
        chunk_infos.push((chunk_pos, t0, t1, counts));
    }
    let index_pos = out.len() as u64;
    let conns: Vec<u32> = (0..3).filter(|&c| seen[c as usize]).collect();
    for &c in &conns {
        connection(&mut out, c);
    }
    for (pos, t0, t1, counts) in &chunk_infos {
        let mut d = Vec::new();
        for (c, n) in counts {
            d.extend_from_slice(&c.to_le_bytes());
            d.extend_from_slice(&n.to_le_bytes());
        }
        record(
            &mut out,
            &[
                ("op", &[0x06]),
                ("ver", &1u32.to_le_bytes()),
                ("chunk_pos", &pos.to_le_bytes()),
                ("start_time", &time_bytes(*t0)),
                ("end_time", &time_bytes(*t1)),
                ("count", &(counts.len() as u32).to_le_bytes()),
            ],
            &d,
        );
    }
    let mut header = Vec::new();
    record(
        &mut header,
        &[
            ("op", &[0x03]),
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &(conns.len() as u32).to_le_bytes()),
            ("chunk_count", &(chunk_infos.len() as u32).to_le_bytes()),
        ],
        &[],
    );
    // Pad the bag header record to 4096 bytes with spaces in its data, as rosbag does.
    let hlen = header.len();
    let pad = 4096 - hlen;
    header.truncate(hlen - 4);
    header.extend_from_slice(&(pad as u32).to_le_bytes());
    header.resize(4096, b' ');
    out[header_at..header_at + 4096].copy_from_slice(&header);
    Ok(out)
}

/// Writes records as a bag file, atomically.
pub fn write_bag(path: &Path, records: &[LogRecord], compression: Compression) -> Result<()> {
    let bytes = encode_bag(records, compression, 512)
        .map_err(|source| crate::Error::Write { path: path.to_path_buf(), cause: source })?;
    crate::write_bytes_atomic(path, &bytes)
}
