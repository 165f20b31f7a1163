//! ROS1 bags, format 2.0 (ROS wiki "Bags/Format/2.0"): the record layer, read as a stream.
//!
//! A bag is the magic line `#ROSBAG V2.0\n`, then records `header_len: u32, header, data_len: u32,
//! data`, where the header is a list of `field_len: u32, name=value` fields and `op` gives the
//! record type: a bag header (op 3), chunks (op 5, compression `none`, `bz2` or `lz4` — an LZ4
//! frame, as `roslz4` writes), each followed by index-data records (op 4), and at `index_pos` the
//! connection (op 7) and chunk-info (op 6) records. Inside a chunk, connection and message-data
//! (op 2) records.
//!
//! Hand-written rather than with the `rosbag` crate (0.6.3): its errors carry no byte offset
//! (`InvalidHeader`, `OutOfBounds`), it memory-maps the file (a file truncated while mapped is a
//! SIGBUS, not an error) and pulls the C `lz4-sys` and `bzip2-sys`; the record format is small.
//! Here bz2 is `bzip2` on the pure-Rust `libbz2-rs-sys`, lz4 is `lz4_flex`.
//!
//! The reader holds one decompressed chunk at a time and checks everything the format states:
//! lengths against the file size, each index-data count against the chunk it follows, the chunk
//! and connection counts of the bag header, and the declared type and md5sum of every topic it
//! decodes. Messages are decoded from the chunks in file order (not re-sorted by time: the intel
//! bag's 631 backward scan steps are the original log's); the stamp of a scan or an odometry
//! sample is the one in its message header (the record time is the time it was written). The
//! mounting `robot_from_sensor` of a scan is the `/tf_static` transform whose child is the scan's
//! `frame_id` (one level, the parent taken as the robot), when one came before it; else identity.

use super::reading::{next_record, open, read_err, read_up_to, Ahead, DecodeAhead};
use super::record::LogRecord;
use super::ros_msg::{self, MsgKind};
pub use super::topics::BagTopics;
use super::topics::{check_selected_topics, topic_use, MessageDecoder, Use};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";
/// Largest record header accepted (real headers are under 100 bytes; this bounds allocations).
const MAX_HEADER_LEN: u32 = 1 << 20;
/// Largest decompressed chunk accepted, bytes: 64 MiB. rosbag writes 768 KiB chunks by default
/// (`--chunksize`), so a real chunk is far below; the reader holds one decompressed chunk and its
/// decoded messages at a time, so this bounds a bag's memory whatever its headers claim.
/// Decompression itself stops at the chunk's declared `size` (+1 byte to tell "more"), so a
/// small chunk that inflates to gigabytes (a decompression bomb) is refused after `size` bytes.
pub const MAX_CHUNK_SIZE: u32 = 64 << 20;

/// Chunk compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compression {
    None,
    Bz2,
    Lz4,
}

impl Compression {
    pub fn name(self) -> &'static str {
        match self {
            Compression::None => "none",
            Compression::Bz2 => "bz2",
            Compression::Lz4 => "lz4",
        }
    }
}

/// A connection: a topic and its message type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connection {
    pub id: u32,
    pub topic: String,
    pub msg_type: String,
    pub md5sum: String,
}

/// One parsed record (the data of chunks and messages borrowed from the input).
#[derive(Debug, PartialEq)]
pub enum Record<'a> {
    BagHeader { index_pos: u64, conn_count: u32, chunk_count: u32 },
    Chunk { compression: Compression, size: u32, data: &'a [u8] },
    Connection(Connection),
    Message { conn: u32, data: &'a [u8] },
    IndexData { conn: u32, count: u32 },
    ChunkInfo { count: u32 },
}

/// The fields of a record header, `name=value`.
/// `(name, value)` pairs of a record header.
type HeaderFields<'a> = Vec<(&'a [u8], &'a [u8])>;

fn header_fields(header: &[u8]) -> Result<HeaderFields<'_>, String> {
    let mut fields = Vec::new();
    let mut pos = 0;
    while pos < header.len() {
        let len = le_u32(header, pos).ok_or_else(|| format!("header byte {pos}: field length cut short"))? as usize;
        pos += 4;
        if header.len() - pos < len {
            return Err(format!("header byte {pos}: field of {len} bytes overruns the {}-byte header", header.len()));
        }
        let field = &header[pos..pos + len];
        let eq =
            field.iter().position(|&b| b == b'=').ok_or_else(|| format!("header byte {pos}: field without '='"))?;
        fields.push((&field[..eq], &field[eq + 1..]));
        pos += len;
    }
    Ok(fields)
}

fn le_u32(buf: &[u8], pos: usize) -> Option<u32> {
    Some(u32::from_le_bytes(buf.get(pos..pos.checked_add(4)?)?.try_into().ok()?))
}

fn field<'a>(fields: &[(&[u8], &'a [u8])], name: &str) -> Result<&'a [u8], String> {
    fields
        .iter()
        .find(|(n, _)| *n == name.as_bytes())
        .map(|(_, v)| *v)
        .ok_or_else(|| format!("record header has no '{name}' field"))
}

fn field_u32(fields: &[(&[u8], &[u8])], name: &str) -> Result<u32, String> {
    let v = field(fields, name)?;
    v.try_into().map(u32::from_le_bytes).map_err(|_| format!("field '{name}' has {} bytes, expected 4", v.len()))
}

fn field_u64(fields: &[(&[u8], &[u8])], name: &str) -> Result<u64, String> {
    let v = field(fields, name)?;
    v.try_into().map(u64::from_le_bytes).map_err(|_| format!("field '{name}' has {} bytes, expected 8", v.len()))
}

fn field_str(fields: &[(&[u8], &[u8])], name: &str) -> Result<String, String> {
    String::from_utf8(field(fields, name)?.to_vec()).map_err(|_| format!("field '{name}' is not UTF-8"))
}

/// Parses one record from its header and data bytes.
pub fn parse_record<'a>(header: &[u8], data: &'a [u8]) -> Result<Record<'a>, String> {
    let fields = header_fields(header)?;
    let op = field(&fields, "op")?;
    let op = match op {
        [b] => *b,
        _ => return Err(format!("field 'op' has {} bytes, expected 1", op.len())),
    };
    Ok(match op {
        0x03 => Record::BagHeader {
            index_pos: field_u64(&fields, "index_pos")?,
            conn_count: field_u32(&fields, "conn_count")?,
            chunk_count: field_u32(&fields, "chunk_count")?,
        },
        0x05 => {
            let compression = match field(&fields, "compression")? {
                b"none" => Compression::None,
                b"bz2" => Compression::Bz2,
                b"lz4" => Compression::Lz4,
                other => {
                    return Err(format!(
                        "unknown chunk compression {:?} (expected none, bz2 or lz4)",
                        String::from_utf8_lossy(other)
                    ))
                }
            };
            Record::Chunk { compression, size: field_u32(&fields, "size")?, data }
        }
        0x07 => {
            let id = field_u32(&fields, "conn")?;
            let topic = field_str(&fields, "topic")?;
            let info = header_fields(data).map_err(|e| format!("connection data: {e}"))?;
            Record::Connection(Connection {
                id,
                topic,
                msg_type: field_str(&info, "type").map_err(|e| format!("connection data: {e}"))?,
                md5sum: field_str(&info, "md5sum").map_err(|e| format!("connection data: {e}"))?,
            })
        }
        0x02 => {
            field_u64(&fields, "time")?;
            Record::Message { conn: field_u32(&fields, "conn")?, data }
        }
        0x04 => {
            let ver = field_u32(&fields, "ver")?;
            if ver != 1 {
                return Err(format!("index data version {ver}, expected 1"));
            }
            let count = field_u32(&fields, "count")?;
            if data.len() as u64 != count as u64 * 12 {
                return Err(format!(
                    "index data of {count} entries has {} bytes, expected {}",
                    data.len(),
                    count as u64 * 12
                ));
            }
            Record::IndexData { conn: field_u32(&fields, "conn")?, count }
        }
        0x06 => {
            field_u32(&fields, "ver")?;
            field_u64(&fields, "chunk_pos")?;
            Record::ChunkInfo { count: field_u32(&fields, "count")? }
        }
        other => return Err(format!("unknown record op 0x{other:02x}")),
    })
}

/// Splits the record at `pos` of an in-memory buffer into header, data and the next position.
pub fn split_record(buf: &[u8], pos: usize) -> Result<(&[u8], &[u8], usize), String> {
    let hlen = le_u32(buf, pos).ok_or("record header length cut short")? as usize;
    let hstart = pos + 4;
    if buf.len() - hstart < hlen {
        return Err(format!("record header of {hlen} bytes overruns the buffer"));
    }
    let dpos = hstart + hlen;
    let dlen = le_u32(buf, dpos).ok_or("record data length cut short")? as usize;
    let dstart = dpos + 4;
    if buf.len() - dstart < dlen {
        return Err(format!("record data of {dlen} bytes overruns the buffer ({} left)", buf.len() - dstart));
    }
    Ok((&buf[hstart..dpos], &buf[dstart..dstart + dlen], dstart + dlen))
}

/// A streaming bag reader: [`LogRecord`]s from the chunks, in file order.
pub struct BagLog<R> {
    path: PathBuf,
    reader: R,
    offset: u64,
    file_len: u64,
    topics: BagTopics,
    uses: BTreeMap<u32, Use>,
    connections: BTreeMap<u32, Connection>,
    decoder: MessageDecoder,
    ahead: Ahead,
    index_pos: u64,
    conn_count: u32,
    chunk_count: u32,
    chunks: u32,
    chunk_infos: u32,
    index_connections: u32,
    last_chunk_offset: u64,
    last_chunk_counts: BTreeMap<u32, u32>,
    header_buf: Vec<u8>,
    data_buf: Vec<u8>,
    chunk_buf: Vec<u8>,
}

impl BagLog<std::io::BufReader<std::fs::File>> {
    /// Opens a bag file.
    pub fn open(path: &Path, topics: &BagTopics) -> Result<Self> {
        let file = open(path)?;
        let len = file.metadata().map_err(|e| read_err(path, e))?.len();
        BagLog::from_reader(std::io::BufReader::with_capacity(1 << 16, file), path, len, topics)
    }
}

impl<R: Read> BagLog<R> {
    /// Reads a bag from any reader of `len` bytes; `path` names it in errors.
    pub fn from_reader(mut reader: R, path: &Path, len: u64, topics: &BagTopics) -> Result<Self> {
        let mut magic = [0u8; 13];
        let n = read_up_to(&mut reader, &mut magic).map_err(|e| read_err(path, e))?;
        if magic[..n] != *MAGIC {
            let shown = String::from_utf8_lossy(&magic[..n]).trim_end().to_string();
            return Err(Error::offset(
                path,
                0,
                format!("not a ROS1 bag 2.0: starts with {shown:?}, expected \"#ROSBAG V2.0\""),
            ));
        }
        let mut log = BagLog {
            path: path.to_path_buf(),
            reader,
            offset: MAGIC.len() as u64,
            file_len: len,
            topics: topics.clone(),
            uses: BTreeMap::new(),
            connections: BTreeMap::new(),
            decoder: MessageDecoder::default(),
            ahead: Ahead::default(),
            index_pos: 0,
            conn_count: 0,
            chunk_count: 0,
            chunks: 0,
            chunk_infos: 0,
            index_connections: 0,
            last_chunk_offset: 0,
            last_chunk_counts: BTreeMap::new(),
            header_buf: Vec::new(),
            data_buf: Vec::new(),
            chunk_buf: Vec::new(),
        };
        let at = log.offset;
        match log.read_record()? {
            Some(Record::BagHeader { index_pos, conn_count, chunk_count }) => {
                if index_pos == 0 {
                    return Err(
                        log.err(at, "bag header has index_pos 0: the bag was not closed (run `rosbag reindex`)")
                    );
                }
                if index_pos > len {
                    return Err(log.err(at, format!("bag header puts the index at byte {index_pos}, beyond the end of the file ({len} bytes): the bag is truncated")));
                }
                log.index_pos = index_pos;
                log.conn_count = conn_count;
                log.chunk_count = chunk_count;
            }
            Some(other) => {
                let name = record_name(&other);
                return Err(log.err(at, format!("first record is {name}, expected the bag header")));
            }
            None => return Err(log.err(at, "file ends before the bag header: the bag is truncated")),
        }
        Ok(log)
    }

    /// The connections seen so far, by id.
    pub fn connections(&self) -> &BTreeMap<u32, Connection> {
        &self.connections
    }

    fn err(&self, offset: u64, msg: impl Into<String>) -> Error {
        Error::offset(&self.path, offset, msg)
    }

    fn read_exact_at(&mut self, len: u64, what: &str, buf_is_data: bool) -> Result<()> {
        let at = self.offset;
        if self.file_len.saturating_sub(at) < len {
            return Err(self.err(
                at,
                format!(
                    "{what} of {len} bytes runs past the end of the file ({} bytes): the bag is truncated",
                    self.file_len
                ),
            ));
        }
        let buf = if buf_is_data { &mut self.data_buf } else { &mut self.header_buf };
        buf.resize(len as usize, 0);
        self.reader.read_exact(buf).map_err(|e| Error::offset(&self.path, at, format!("{what}: {e}")))?;
        self.offset += len;
        Ok(())
    }

    fn read_len(&mut self, what: &str) -> Result<u32> {
        self.read_exact_at(4, what, false)?;
        Ok(u32::from_le_bytes([self.header_buf[0], self.header_buf[1], self.header_buf[2], self.header_buf[3]]))
    }

    /// Reads the next top-level record; `None` at the end of the file.
    fn read_record(&mut self) -> Result<Option<Record<'_>>> {
        let at = self.offset;
        if at == self.file_len {
            return Ok(None);
        }
        let hlen = self.read_len("record header length")?;
        if hlen > MAX_HEADER_LEN {
            return Err(self
                .err(at, format!("record header length {hlen} exceeds {MAX_HEADER_LEN}: not a record (corrupt bag)")));
        }
        self.read_exact_at(hlen as u64, "record header", false)?;
        let header = std::mem::take(&mut self.header_buf);
        let dlen = self.read_len("record data length");
        let dlen = match dlen {
            Ok(d) => d,
            Err(e) => {
                self.header_buf = header;
                return Err(e);
            }
        };
        let data_read = self.read_exact_at(dlen as u64, "record data", true);
        self.header_buf = header;
        data_read?;
        parse_record(&self.header_buf, &self.data_buf).map(Some).map_err(|msg| Error::offset(&self.path, at, msg))
    }

    /// Advances until some records are pending or the bag ends.
    fn fill(&mut self) -> Result<()> {
        while self.ahead.records.is_empty() {
            let at = self.offset;
            let in_index = at >= self.index_pos;
            let record = self.read_record()?;
            let Some(record) = record else {
                return self.finish(at);
            };
            match record {
                Record::Chunk { compression, size, .. } if !in_index => {
                    self.check_last_chunk_index(at)?;
                    self.chunks += 1;
                    self.last_chunk_offset = at;
                    self.decode_chunk(at, compression, size)?;
                }
                Record::IndexData { conn, count } if !in_index => {
                    let held = self.last_chunk_counts.remove(&conn).unwrap_or(0);
                    if held != count || self.chunks == 0 {
                        return Err(self.err(at, format!(
                            "index data lists {count} messages on connection {conn} for the chunk at byte {}, which holds {held}: corrupt chunk or index",
                            self.last_chunk_offset
                        )));
                    }
                }
                Record::Connection(c) if in_index => {
                    self.index_connections += 1;
                    match self.connections.get(&c.id) {
                        Some(seen) if *seen != c => {
                            return Err(self.err(
                                at,
                                format!("connection {} in the index differs from the one in the chunks", c.id),
                            ))
                        }
                        Some(_) => {}
                        None => self.register(at, c)?,
                    }
                }
                Record::ChunkInfo { .. } if in_index => self.chunk_infos += 1,
                other => {
                    let name = record_name(&other);
                    let section = if in_index { "index section" } else { "chunk section" };
                    return Err(self.err(at, format!("unexpected {name} record in the {section}")));
                }
            }
            if !in_index && self.offset > self.index_pos {
                return Err(self.err(
                    at,
                    format!("record runs over the index position {} given by the bag header", self.index_pos),
                ));
            }
        }
        Ok(())
    }

    fn check_last_chunk_index(&self, at: u64) -> Result<()> {
        if let Some((conn, count)) = self.last_chunk_counts.iter().find(|(_, &c)| c > 0) {
            return Err(self.err(
                at,
                format!(
                    "the chunk at byte {} holds {count} messages on connection {conn} that no index data lists",
                    self.last_chunk_offset
                ),
            ));
        }
        Ok(())
    }

    fn finish(&mut self, at: u64) -> Result<()> {
        self.check_last_chunk_index(at)?;
        if at < self.index_pos {
            return Err(
                self.err(at, format!("file ends before the index at byte {}: the bag is truncated", self.index_pos))
            );
        }
        if self.chunks != self.chunk_count || self.chunk_infos != self.chunk_count {
            return Err(self.err(
                at,
                format!(
                    "bag header announces {} chunks; found {} chunks and {} chunk infos",
                    self.chunk_count, self.chunks, self.chunk_infos
                ),
            ));
        }
        if self.index_connections != self.conn_count {
            return Err(self.err(
                at,
                format!(
                    "bag header announces {} connections; the index lists {}",
                    self.conn_count, self.index_connections
                ),
            ));
        }
        check_selected_topics(&self.topics, self.connections.values().map(|c| c.topic.as_str()))
            .map_err(|msg| Error::file(&self.path, msg))?;
        self.ahead.ended = true;
        Ok(())
    }

    fn register(&mut self, at: u64, c: Connection) -> Result<()> {
        let is_type = |kind: MsgKind| c.msg_type == kind.type_name();
        let (use_, kind) = topic_use(&self.topics, &c.topic, is_type, c.msg_type == ros_msg::TF_MESSAGE_TYPE);
        if let Some(kind) = kind {
            if !is_type(kind) {
                return Err(self.err(
                    at,
                    format!("wrong message type: topic {:?} is {}, expected {}", c.topic, c.msg_type, kind.type_name()),
                ));
            }
            if c.md5sum != kind.md5sum() && c.md5sum != "*" {
                return Err(self.err(
                    at,
                    format!(
                        "wrong message type: topic {:?} ({}) has md5sum {}, expected {}",
                        c.topic,
                        c.msg_type,
                        c.md5sum,
                        kind.md5sum()
                    ),
                ));
            }
        }
        self.uses.insert(c.id, use_);
        self.connections.insert(c.id, c);
        Ok(())
    }

    fn decode_chunk(&mut self, at: u64, compression: Compression, size: u32) -> Result<()> {
        if size > MAX_CHUNK_SIZE {
            return Err(self.err(
                at,
                format!("chunk size {size} exceeds {MAX_CHUNK_SIZE} bytes (64 MiB; rosbag writes 768 KiB chunks)"),
            ));
        }
        let mut chunk = std::mem::take(&mut self.chunk_buf);
        chunk.clear();
        let result = decompress(compression, &self.data_buf, size, &mut chunk)
            .map_err(|msg| self.err(at, format!("corrupt {} chunk: {msg}", compression.name())))
            .and_then(|()| self.decode_chunk_records(at, &chunk));
        self.chunk_buf = chunk;
        result
    }

    fn decode_chunk_records(&mut self, at: u64, chunk: &[u8]) -> Result<()> {
        let mut pos = 0;
        while pos < chunk.len() {
            let here = pos;
            let in_chunk =
                |msg: String| Error::offset(&self.path, at, format!("chunk: uncompressed byte {here}: {msg}"));
            let (header, data, next) = split_record(chunk, pos).map_err(in_chunk)?;
            let record = parse_record(header, data).map_err(in_chunk)?;
            match record {
                Record::Connection(c) => {
                    if let Some(seen) = self.connections.get(&c.id) {
                        if *seen != c {
                            return Err(in_chunk(format!("connection {} redefined", c.id)));
                        }
                    } else {
                        self.register(at, c)?;
                    }
                }
                Record::Message { conn, data } => {
                    let Some(&use_) = self.uses.get(&conn) else {
                        return Err(in_chunk(format!("message on connection {conn} before its connection record")));
                    };
                    *self.last_chunk_counts.entry(conn).or_insert(0) += 1;
                    let decoded = self.decoder.decode(use_, &mut ros_msg::Cursor::new(data)).transpose();
                    match decoded {
                        Some(Ok(r)) => self.ahead.records.push_back(r),
                        Some(Err(e)) => {
                            let topic = self.connections.get(&conn).map(|c| c.topic.clone()).unwrap_or_default();
                            return Err(in_chunk(format!(
                                "message on {topic:?}: byte {} of the message: {}",
                                e.offset, e.msg
                            )));
                        }
                        None => {}
                    }
                }
                other => return Err(in_chunk(format!("unexpected {} record inside a chunk", record_name(&other)))),
            }
            pos = next;
        }
        Ok(())
    }
}

fn record_name(r: &Record) -> &'static str {
    match r {
        Record::BagHeader { .. } => "bag header",
        Record::Chunk { .. } => "chunk",
        Record::Connection(_) => "connection",
        Record::Message { .. } => "message data",
        Record::IndexData { .. } => "index data",
        Record::ChunkInfo { .. } => "chunk info",
    }
}

/// Decompresses a chunk into `out`, which must come out at exactly `size` bytes.
pub fn decompress(compression: Compression, data: &[u8], size: u32, out: &mut Vec<u8>) -> Result<(), String> {
    match compression {
        Compression::None => decompress_capped(data, size, out),
        Compression::Bz2 => decompress_capped(bzip2::read::BzDecoder::new(data), size, out),
        Compression::Lz4 => decompress_capped(lz4_flex::frame::FrameDecoder::new(data), size, out),
    }
}

/// Reads a decompressing `stream` into `out`, which must come out at exactly `size` bytes; it is
/// read at most one byte past `size`, so a decompression bomb stops there, not at its end.
pub(crate) fn decompress_capped(stream: impl Read, size: u32, out: &mut Vec<u8>) -> Result<(), String> {
    let size = size as usize;
    // Never trust `size` for the allocation beyond a bound: a corrupt header must not OOM.
    out.reserve(size.min(MAX_CHUNK_SIZE as usize));
    stream.take(size as u64 + 1).read_to_end(out).map_err(|e| e.to_string())?;
    if out.len() != size {
        return Err(format!(
            "decompresses to {}{} bytes, the header says {size}",
            out.len(),
            if out.len() > size { "+" } else { "" }
        ));
    }
    Ok(())
}

impl<R: Read> DecodeAhead for BagLog<R> {
    fn ahead(&mut self) -> &mut Ahead {
        &mut self.ahead
    }
    fn decode_more(&mut self) -> Result<()> {
        self.fill()
    }
}

impl<R: Read> Iterator for BagLog<R> {
    type Item = Result<LogRecord>;
    fn next(&mut self) -> Option<Self::Item> {
        next_record(self)
    }
}
