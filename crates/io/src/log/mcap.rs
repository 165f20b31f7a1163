//! ROS 2 bags in MCAP storage (mcap.dev spec, ROS 2 profile): a `.mcap` file, or the rosbag2
//! directory that holds one beside its `metadata.yaml`, read as a stream of [`LogRecord`]s.
//!
//! An MCAP file is the magic `89 'MCAP0' 0d 0a`, records `opcode: u8, length: u64, body`, and
//! the magic again. The data section holds a header (op 1), schemas (op 3: id, type name such as
//! `sensor_msgs/msg/LaserScan`, encoding `ros2msg`, definition), channels (op 4: id, schema id,
//! topic, message encoding `cdr`, metadata) and messages (op 5: channel id, sequence, log and
//! publish times, the CDR bytes), alone or in chunks (op 6: start and end times, uncompressed
//! size and CRC-32, compression `""`, `lz4` or `zstd`, the records); then a data end (op 15), the
//! summary section (schemas and channels again, statistics, indexes) and the footer (op 2).
//! Records of other opcodes are skipped, as the spec asks.
//!
//! Hand-written like the ROS1 reader rather than with the `mcap` crate (0.26): with its default
//! features off it still adds 16 crates to the build, two proc-macro stacks among them
//! (`binrw_derive`, `darling` for `enumset`), 72 s of CPU on this machine for a clean debug
//! build, and its errors carry no byte offset. Chunks: uncompressed, `lz4` (an LZ4 frame,
//! `lz4_flex`) and `zstd` (`ruzstd`, pure Rust).
//!
//! The reader holds one decompressed chunk at a time and checks what the file states: record
//! lengths against the file size, each chunk's uncompressed size and (when not 0) CRC, that the
//! file ends with the footer and the magic, that every message's channel was defined before it,
//! and the message counts of the statistics record against the messages read. Topics are chosen
//! as in ROS1 bags ([`BagTopics`]) by the schema's type name; a topic that is read must be CDR.
//! Messages are decoded in file order (rosbags and rosbag2 write them in the order recorded); the
//! stamps are those of the message headers.

use super::bag::{decompress_capped, MAX_CHUNK_SIZE};
use super::kitti_raw::Cutter;
use super::reading::{next_record, open, read_err, read_up_to, Ahead, DecodeAhead};
use super::record::LogRecord;
use super::topics::{check_selected_topics, ros2_topic_use, BagTopics, MessageDecoder, Use};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Largest record outside a chunk that is read into memory (a chunk is bounded by
/// [`MAX_CHUNK_SIZE`] after decompression and by this before); other records are skipped unread.
const MAX_RECORD_LEN: u64 = MAX_CHUNK_SIZE as u64;

mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const STATISTICS: u8 = 0x0b;
    pub const DATA_END: u8 = 0x0f;
}

/// A channel: a topic, its message type (the schema's name) and encoding.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Channel {
    pub id: u16,
    pub topic: String,
    pub msg_type: String,
    pub message_encoding: String,
}

/// The storage file of a rosbag2 directory (its one `.mcap` or `.db3` file), or `path` itself.
pub fn storage_file(path: &Path) -> Result<PathBuf> {
    super::reading::rosbag2_storage_file(path)
}

/// A little-endian field reader over a record body; errors name the field.
struct Fields<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Fields<'a> {
    fn bytes(&mut self, n: u64, what: &str) -> Result<&'a [u8], String> {
        let left = (self.buf.len() - self.pos) as u64;
        if left < n {
            return Err(format!("{what}: {n} bytes needed at byte {} of the record, {left} left", self.pos));
        }
        let s = &self.buf[self.pos..self.pos + n as usize];
        self.pos += n as usize;
        Ok(s)
    }
    fn u16(&mut self, what: &str) -> Result<u16, String> {
        Ok(u16::from_le_bytes(self.bytes(2, what)?.try_into().unwrap_or([0; 2])))
    }
    fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.bytes(4, what)?.try_into().unwrap_or([0; 4])))
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.bytes(8, what)?.try_into().unwrap_or([0; 8])))
    }
    fn string(&mut self, what: &str) -> Result<String, String> {
        let n = self.u32(what)?;
        String::from_utf8(self.bytes(n as u64, what)?.to_vec()).map_err(|_| format!("{what} is not UTF-8"))
    }
    fn rest(&mut self) -> &'a [u8] {
        let s = &self.buf[self.pos..];
        self.pos = self.buf.len();
        s
    }
}

/// The counts of a statistics record: all messages, and by channel.
struct Statistics {
    messages: u64,
    by_channel: BTreeMap<u16, u64>,
}

/// Where the reader is in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Section {
    Data,
    Summary,
}

/// A streaming MCAP reader: [`LogRecord`]s from the messages, in file order.
pub struct McapLog<R> {
    path: PathBuf,
    reader: R,
    offset: u64,
    file_len: u64,
    topics: BagTopics,
    schemas: BTreeMap<u16, String>,
    channels: BTreeMap<u16, Channel>,
    uses: BTreeMap<u16, Use>,
    decoder: MessageDecoder,
    ahead: Ahead,
    section: Section,
    messages: BTreeMap<u16, u64>,
    statistics: Option<Statistics>,
    record_buf: Vec<u8>,
    chunk_buf: Vec<u8>,
}

impl McapLog<std::io::BufReader<std::fs::File>> {
    /// Opens a `.mcap` file, or the one in a rosbag2 directory.
    pub fn open(path: &Path, topics: &BagTopics) -> Result<Self> {
        let path = storage_file(path)?;
        let file = open(&path)?;
        let len = file.metadata().map_err(|e| read_err(&path, e))?.len();
        McapLog::from_reader(std::io::BufReader::with_capacity(1 << 16, file), &path, len, topics)
    }
}

impl<R: Read> McapLog<R> {
    /// Reads an MCAP file from any reader of `len` bytes; `path` names it in errors.
    pub fn from_reader(mut reader: R, path: &Path, len: u64, topics: &BagTopics) -> Result<Self> {
        let mut magic = [0u8; 8];
        let n = read_up_to(&mut reader, &mut magic).map_err(|e| read_err(path, e))?;
        if magic[..n] != MAGIC[..] {
            return Err(Error::offset(
                path,
                0,
                format!("not an MCAP file: starts with {:02x?}, expected the MCAP magic", &magic[..n]),
            ));
        }
        let mut log = McapLog {
            path: path.to_path_buf(),
            reader,
            offset: MAGIC.len() as u64,
            file_len: len,
            topics: topics.clone(),
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            uses: BTreeMap::new(),
            decoder: MessageDecoder::default(),
            ahead: Ahead::default(),
            section: Section::Data,
            messages: BTreeMap::new(),
            statistics: None,
            record_buf: Vec::new(),
            chunk_buf: Vec::new(),
        };
        let at = log.offset;
        match log.read_record_head()? {
            Some((op::HEADER, len)) => log.read_body(at, len)?,
            Some((other, _)) => {
                return Err(log.err(at, format!("first record has opcode 0x{other:02x}, expected the header (0x01)")))
            }
            None => return Err(log.err(at, "file ends before the header record: the file is truncated")),
        }
        Ok(log)
    }

    /// Cuts the messages of the point cloud topic ([`BagTopics::cloud`]) with `cutter`.
    pub fn cutting_clouds(mut self, cutter: Option<Cutter>) -> Self {
        self.decoder.cloud_cutter = cutter;
        self
    }

    /// The channels seen so far, by id.
    pub fn channels(&self) -> &BTreeMap<u16, Channel> {
        &self.channels
    }

    fn err(&self, offset: u64, msg: impl Into<String>) -> Error {
        Error::offset(&self.path, offset, msg)
    }

    fn truncated(&self, at: u64, what: &str, len: u64) -> Error {
        self.err(
            at,
            format!(
                "{what} of {len} bytes runs past the end of the file ({} bytes): the file is truncated",
                self.file_len
            ),
        )
    }

    /// Reads an opcode and a length; `None` at the end of the file.
    fn read_record_head(&mut self) -> Result<Option<(u8, u64)>> {
        let at = self.offset;
        if at == self.file_len {
            return Ok(None);
        }
        if self.file_len - at < 9 {
            return Err(self.truncated(at, "record opcode and length", 9));
        }
        let mut head = [0u8; 9];
        self.reader.read_exact(&mut head).map_err(|e| self.err(at, format!("record head: {e}")))?;
        self.offset += 9;
        let len = u64::from_le_bytes(head[1..].try_into().unwrap_or([0; 8]));
        if self.file_len - self.offset < len {
            return Err(self.truncated(at, &format!("record (opcode 0x{:02x})", head[0]), len));
        }
        Ok(Some((head[0], len)))
    }

    /// Reads a record body of `len` bytes into `record_buf`.
    fn read_body(&mut self, at: u64, len: u64) -> Result<()> {
        if len > MAX_RECORD_LEN {
            return Err(self.err(at, format!("record of {len} bytes exceeds {MAX_RECORD_LEN} bytes (64 MiB)")));
        }
        self.record_buf.resize(len as usize, 0);
        let body_at = self.offset;
        self.reader
            .read_exact(&mut self.record_buf)
            .map_err(|e| Error::offset(&self.path, body_at, format!("record body: {e}")))?;
        self.offset += len;
        Ok(())
    }

    fn skip_body(&mut self, at: u64, len: u64) -> Result<()> {
        let copied = std::io::copy(&mut (&mut self.reader).take(len), &mut std::io::sink())
            .map_err(|e| Error::offset(&self.path, at, format!("record body: {e}")))?;
        if copied != len {
            return Err(self.truncated(at, "record", len));
        }
        self.offset += len;
        Ok(())
    }

    /// Advances until some records are pending or the file ends.
    fn fill(&mut self) -> Result<()> {
        while self.ahead.records.is_empty() && !self.ahead.ended {
            let at = self.offset;
            let Some((opcode, len)) = self.read_record_head()? else {
                return Err(self.err(at, "file ends before the footer record: the file is truncated"));
            };
            let in_data = self.section == Section::Data;
            match opcode {
                op::SCHEMA | op::CHANNEL | op::STATISTICS | op::CHUNK | op::MESSAGE => {
                    self.read_body(at, len)?;
                    let body = std::mem::take(&mut self.record_buf);
                    let done = match opcode {
                        op::CHUNK if in_data => self.decode_chunk(at, &body),
                        op::MESSAGE if in_data => self.message(&body).map_err(|m| self.err(at, m)),
                        op::STATISTICS => self.read_statistics(&body).map_err(|m| self.err(at, m)),
                        op::SCHEMA | op::CHANNEL => self.definition(opcode, &body).map_err(|m| self.err(at, m)),
                        _ => Err(self.err(at, format!("record with opcode 0x{opcode:02x} in the summary section"))),
                    };
                    self.record_buf = body;
                    done?;
                }
                op::DATA_END if in_data => {
                    self.skip_body(at, len)?;
                    self.section = Section::Summary;
                }
                op::FOOTER => {
                    self.skip_body(at, len)?;
                    self.finish()?;
                }
                op::HEADER | op::DATA_END => {
                    return Err(self.err(at, format!("a second record with opcode 0x{opcode:02x}")));
                }
                _ => self.skip_body(at, len)?,
            }
        }
        Ok(())
    }

    /// After the footer: the closing magic, the file's end, the counts.
    fn finish(&mut self) -> Result<()> {
        let at = self.offset;
        let mut magic = [0u8; 8];
        let n = read_up_to(&mut self.reader, &mut magic).map_err(|e| read_err(&self.path, e))?;
        if magic[..n] != MAGIC[..] {
            return Err(self.err(at, "the footer is not followed by the MCAP magic: the file is truncated or corrupt"));
        }
        if at + 8 != self.file_len {
            return Err(self.err(at + 8, format!("{} bytes after the closing magic", self.file_len - at - 8)));
        }
        if let Some(stats) = &self.statistics {
            let read: u64 = self.messages.values().sum();
            if stats.messages != read {
                return Err(Error::file(
                    &self.path,
                    format!("the statistics record counts {} messages; the file holds {read}", stats.messages),
                ));
            }
            for (id, &count) in &stats.by_channel {
                let held = self.messages.get(id).copied().unwrap_or(0);
                if held != count {
                    return Err(Error::file(
                        &self.path,
                        format!("the statistics record counts {count} messages on channel {id}; the file holds {held}"),
                    ));
                }
            }
        }
        check_selected_topics(&self.topics, self.channels.values().map(|c| c.topic.as_str()))
            .map_err(|msg| Error::file(&self.path, msg))?;
        self.ahead.ended = true;
        Ok(())
    }

    fn read_statistics(&mut self, body: &[u8]) -> Result<(), String> {
        let mut f = Fields { buf: body, pos: 0 };
        let messages = f.u64("statistics message_count")?;
        f.bytes(2 + 4 + 4 + 4 + 4 + 8 + 8, "statistics counts and times")?;
        let map_len = f.u32("statistics channel_message_counts")?;
        let map = f.bytes(map_len as u64, "statistics channel_message_counts")?;
        if map.len() % 10 != 0 {
            return Err(format!(
                "statistics channel_message_counts of {} bytes is not a list of 10-byte entries",
                map.len()
            ));
        }
        let by_channel = map
            .chunks_exact(10)
            .map(|e| (u16::from_le_bytes([e[0], e[1]]), u64::from_le_bytes(e[2..].try_into().unwrap_or([0; 8]))))
            .collect();
        self.statistics = Some(Statistics { messages, by_channel });
        Ok(())
    }

    /// A schema or a channel record (in the data or the summary section, or a chunk).
    fn definition(&mut self, opcode: u8, body: &[u8]) -> Result<(), String> {
        let mut f = Fields { buf: body, pos: 0 };
        if opcode == op::SCHEMA {
            let id = f.u16("schema id")?;
            let name = f.string("schema name")?;
            f.string("schema encoding")?;
            match self.schemas.get(&id) {
                Some(seen) if *seen != name => return Err(format!("schema {id} redefined as {name:?} (was {seen:?})")),
                _ => self.schemas.insert(id, name),
            };
            return Ok(());
        }
        let id = f.u16("channel id")?;
        let schema_id = f.u16("channel schema_id")?;
        let topic = f.string("channel topic")?;
        let message_encoding = f.string("channel message_encoding")?;
        let msg_type = match schema_id {
            0 => String::new(),
            s => self
                .schemas
                .get(&s)
                .cloned()
                .ok_or_else(|| format!("channel {id} ({topic:?}) refers to schema {s}, not defined before it"))?,
        };
        let c = Channel { id, topic, msg_type, message_encoding };
        match self.channels.get(&id) {
            Some(seen) if *seen != c => Err(format!("channel {id} redefined")),
            Some(_) => Ok(()),
            None => self.register(c),
        }
    }

    fn register(&mut self, c: Channel) -> Result<(), String> {
        let use_ = ros2_topic_use(&self.topics, &c.topic, &c.msg_type, &c.message_encoding)?;
        self.uses.insert(c.id, use_);
        self.channels.insert(c.id, c);
        Ok(())
    }

    /// A message record: decoded by its channel's use.
    fn message(&mut self, body: &[u8]) -> Result<(), String> {
        let mut f = Fields { buf: body, pos: 0 };
        let channel = f.u16("message channel_id")?;
        f.bytes(4 + 8 + 8, "message sequence and times")?;
        let data = f.rest();
        let Some(&use_) = self.uses.get(&channel) else {
            return Err(format!("message on channel {channel} before its channel record"));
        };
        *self.messages.entry(channel).or_insert(0) += 1;
        if use_ == Use::Ignored {
            return Ok(());
        }
        match self.decoder.decode_cdr(use_, data) {
            Ok(Some(r)) => self.ahead.records.push_back(r),
            Ok(None) => {}
            Err(e) => {
                let topic = self.channels.get(&channel).map(|c| c.topic.as_str()).unwrap_or_default();
                let n = self.messages.values().sum::<u64>();
                return Err(format!(
                    "message {n} of the file, on {topic:?}: byte {} of the message: {}",
                    e.offset, e.msg
                ));
            }
        }
        Ok(())
    }

    fn decode_chunk(&mut self, at: u64, body: &[u8]) -> Result<()> {
        let path = self.path.clone();
        let in_chunk = |msg: String| Error::offset(&path, at, format!("chunk: {msg}"));
        let mut f = Fields { buf: body, pos: 0 };
        let head = (|| -> Result<_, String> {
            f.bytes(16, "chunk message times")?;
            let size = f.u64("chunk uncompressed_size")?;
            let crc = f.u32("chunk uncompressed_crc")?;
            let compression = f.string("chunk compression")?;
            let records_len = f.u64("chunk records length")?;
            let records = f.bytes(records_len, "chunk records")?;
            Ok((size, crc, compression, records))
        })();
        let (size, crc, compression, records) = head.map_err(in_chunk)?;
        if size > MAX_CHUNK_SIZE as u64 {
            return Err(in_chunk(format!("uncompressed size {size} exceeds {MAX_CHUNK_SIZE} bytes (64 MiB)")));
        }
        let mut chunk = std::mem::take(&mut self.chunk_buf);
        chunk.clear();
        let result = (|| -> Result<()> {
            let plain: &[u8] = match compression.as_str() {
                "" => records,
                "lz4" | "zstd" => {
                    let stream: Box<dyn Read + '_> = if compression == "lz4" {
                        Box::new(lz4_flex::frame::FrameDecoder::new(records))
                    } else {
                        Box::new(
                            ruzstd::decoding::StreamingDecoder::new(records)
                                .map_err(|e| in_chunk(format!("corrupt zstd data: {e}")))?,
                        )
                    };
                    decompress_capped(stream, size as u32, &mut chunk)
                        .map_err(|m| in_chunk(format!("corrupt {compression} data: {m}")))?;
                    &chunk
                }
                other => {
                    return Err(in_chunk(format!("unsupported compression {other:?} (expected none, lz4 or zstd)")))
                }
            };
            if plain.len() as u64 != size {
                return Err(in_chunk(format!("{} bytes of records, the header says {size}", plain.len())));
            }
            if crc != 0 && crc32fast::hash(plain) != crc {
                return Err(in_chunk(format!(
                    "CRC-32 of the records is {:08x}, the header says {crc:08x}: corrupt chunk",
                    crc32fast::hash(plain)
                )));
            }
            self.chunk_records(at, plain)
        })();
        self.chunk_buf = chunk;
        result
    }

    fn chunk_records(&mut self, at: u64, plain: &[u8]) -> Result<()> {
        let mut pos = 0usize;
        while pos < plain.len() {
            let here = pos;
            let mut f = Fields { buf: plain, pos };
            let done = (|| {
                let opcode = f.bytes(1, "record opcode")?[0];
                let len = f.u64("record length")?;
                let body = f.bytes(len, "record body")?;
                match opcode {
                    op::MESSAGE => self.message(body),
                    op::SCHEMA | op::CHANNEL => self.definition(opcode, body),
                    other => Err(format!("record with opcode 0x{other:02x} inside a chunk")),
                }
            })();
            done.map_err(|msg| Error::offset(&self.path, at, format!("chunk: uncompressed byte {here}: {msg}")))?;
            pos = f.pos;
        }
        Ok(())
    }
}

impl<R: Read> DecodeAhead for McapLog<R> {
    fn ahead(&mut self) -> &mut Ahead {
        &mut self.ahead
    }
    fn decode_more(&mut self) -> Result<()> {
        self.fill()
    }
}

impl<R: Read> Iterator for McapLog<R> {
    type Item = Result<LogRecord>;
    fn next(&mut self) -> Option<Self::Item> {
        next_record(self)
    }
}
