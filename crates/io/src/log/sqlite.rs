//! ROS 2 bags in SQLite storage (rosbag2's `sqlite3` plugin): a `.db3` file, or the rosbag2
//! directory that holds one beside its `metadata.yaml`, read as a stream of [`LogRecord`]s.
//!
//! The database holds `topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT,
//! serialization_format TEXT, ...)` and `messages(id INTEGER PRIMARY KEY, topic_id INTEGER,
//! timestamp INTEGER, data BLOB)`; rosbag2's schema versions (a `schema` table from version 3;
//! rosbags 0.11 writes 4) differ only in columns that are not read (`offered_qos_profiles`,
//! `type_description_hash`) and in tables beside these two (`metadata`, `message_definitions`).
//! The columns read are checked by name and declared type before the first row.
//!
//! Read with SQLite itself (`rusqlite`, its `bundled` build: a system libsqlite3 may be
//! missing). The file is opened read-only and immutable (`file:…?mode=ro&immutable=1`): SQLite
//! then takes no lock and creates no `-wal`, `-shm` or `-journal` file beside the input, and
//! never writes a byte of it. An immutable open ignores a write-ahead log, so a non-empty `-wal`
//! (or `-journal`) beside the file, data not yet checkpointed into it, is refused rather than
//! silently missed. The SQLite header is checked against the file's size first (a truncated copy
//! is an error at its end, not a "malformed" error at some page).
//!
//! Messages are read in `id` order, the order recorded (rosbag2 and rosbags insert them so), in
//! batches of rows after the last id read, so memory holds one batch of decoded records; each
//! message is decoded by its topic's use ([`BagTopics`], as in ROS1 and MCAP bags), with the CDR
//! decoders of `ros_msg`. Errors name the file and the message's `id`.

use super::bag::MAX_CHUNK_SIZE;
use super::kitti_raw::Cutter;
use super::reading::{next_record, open, read_err, read_up_to, Ahead, DecodeAhead};
use super::record::LogRecord;
use super::topics::{check_selected_topics, ros2_topic_use, BagTopics, MessageDecoder, Use};
use crate::{Error, Result};
use rusqlite::types::{Value, ValueRef};
use rusqlite::{Connection, OpenFlags};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The first 16 bytes of an SQLite database file.
pub const MAGIC: &[u8; 16] = b"SQLite format 3\0";
/// Bytes of the SQLite database header.
const HEADER_LEN: usize = 100;
/// Largest message read into memory (a larger `data` is an error before it is loaded).
const MAX_MESSAGE_LEN: i64 = MAX_CHUNK_SIZE as i64;
/// A batch ends after this many rows or this many message bytes, whichever comes first.
const BATCH_ROWS: i64 = 1024;
const BATCH_BYTES: usize = 16 << 20;

/// The columns that are read, and the type each must be declared with.
const TOPIC_COLUMNS: [(&str, &str); 4] =
    [("id", "INTEGER"), ("name", "TEXT"), ("type", "TEXT"), ("serialization_format", "TEXT")];
const MESSAGE_COLUMNS: [(&str, &str); 3] = [("id", "INTEGER"), ("topic_id", "INTEGER"), ("data", "BLOB")];

/// A topic of the bag and what its messages become.
struct Topic {
    name: String,
    use_: Use,
}

/// A streaming reader of a rosbag2 SQLite database: [`LogRecord`]s in message `id` order.
pub struct Db3Log {
    path: PathBuf,
    conn: Connection,
    topics: BTreeMap<i64, Topic>,
    decoder: MessageDecoder,
    ahead: Ahead,
    /// The `id` of the last message read.
    last_id: i64,
}

/// `file:` URI of a path that opens it read-only and immutable; every byte but unreserved ones
/// and `/` is percent-encoded (a `?` or `#` in the path is then not a URI delimiter).
fn immutable_uri(path: &Path) -> String {
    let mut uri = String::from("file:");
    for &b in path.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri + "?mode=ro&immutable=1"
}

/// Checks the 100-byte header of an SQLite file against the file's length.
fn check_header(path: &Path) -> Result<()> {
    let mut file = open(path)?;
    let len = file.metadata().map_err(|e| read_err(path, e))?.len();
    let mut head = [0u8; HEADER_LEN];
    let n = read_up_to(&mut file, &mut head).map_err(|e| read_err(path, e))?;
    if !head[..n].starts_with(MAGIC) {
        return Err(Error::offset(
            path,
            0,
            "not an SQLite database: the file does not start with \"SQLite format 3\\0\"",
        ));
    }
    if n < HEADER_LEN {
        return Err(Error::offset(
            path,
            n as u64,
            format!("the file ends inside the {HEADER_LEN}-byte SQLite header: the file is truncated"),
        ));
    }
    let be32 = |at: usize| u32::from_be_bytes([head[at], head[at + 1], head[at + 2], head[at + 3]]);
    let page_size = match u16::from_be_bytes([head[16], head[17]]) {
        1 => 65536,
        p => p as u64,
    };
    if !(page_size.is_power_of_two() && (512..=65536).contains(&page_size)) {
        return Err(Error::offset(path, 16, format!("page size {page_size} is not a power of two in 512..=65536")));
    }
    // The page count at byte 28 is valid when the change counter (24) equals byte 92's copy.
    let pages = be32(28) as u64;
    if be32(24) == be32(92) && pages > 0 && len < pages * page_size {
        return Err(Error::offset(
            path,
            len,
            format!(
                "the header gives {pages} pages of {page_size} bytes ({} bytes), the file ends at {len}: the file is truncated",
                pages * page_size
            ),
        ));
    }
    if !len.is_multiple_of(page_size) {
        return Err(Error::offset(
            path,
            len - len % page_size,
            format!("{len} bytes is not a whole number of {page_size}-byte pages: the file is truncated"),
        ));
    }
    Ok(())
}

/// Refuses a non-empty `-wal` or `-journal` file beside the database.
fn refuse_sidecars(path: &Path) -> Result<()> {
    for (suffix, what) in [("-wal", "write-ahead log"), ("-journal", "rollback journal")] {
        let mut name = path.as_os_str().to_owned();
        name.push(suffix);
        let sidecar = PathBuf::from(name);
        if let Ok(meta) = std::fs::metadata(&sidecar) {
            if meta.len() > 0 {
                return Err(Error::file(
                    path,
                    format!(
                        "{} ({} bytes) is beside it: a {what} holds changes not yet in the database, which a \
                         read-only open would miss; open the bag once with sqlite3 (or ros2 bag) to checkpoint it",
                        sidecar.display(),
                        meta.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

impl Db3Log {
    /// Opens a `.db3` file, or the one in a rosbag2 directory.
    pub fn open(path: &Path, topics: &BagTopics) -> Result<Self> {
        let path = super::reading::rosbag2_storage_file(path)?;
        check_header(&path)?;
        refuse_sidecars(&path)?;
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_URI | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn = Connection::open_with_flags(immutable_uri(&path), flags)
            .map_err(|e| Error::file(&path, format!("SQLite cannot open it: {e}")))?;
        let mut log = Db3Log {
            path,
            conn,
            topics: BTreeMap::new(),
            decoder: MessageDecoder::default(),
            ahead: Ahead::default(),
            last_id: i64::MIN,
        };
        log.check_table("topics", &TOPIC_COLUMNS)?;
        log.check_table("messages", &MESSAGE_COLUMNS)?;
        log.read_topics(topics)?;
        check_selected_topics(topics, log.topics.values().map(|t| t.name.as_str()))
            .map_err(|msg| Error::file(&log.path, msg))?;
        Ok(log)
    }

    /// Cuts the messages of the point cloud topic ([`BagTopics::cloud`]) with `cutter`.
    pub fn cutting_clouds(mut self, cutter: Option<Cutter>) -> Self {
        self.decoder.cloud_cutter = cutter;
        self
    }

    fn sql_err(&self, what: &str, e: rusqlite::Error) -> Error {
        Error::file(&self.path, format!("{what}: SQLite: {e}"))
    }

    /// The table exists and has the columns, declared with their types; `id` is its primary key
    /// (the rowid, which the reading in `id` order walks).
    fn check_table(&self, table: &str, want: &[(&str, &str)]) -> Result<()> {
        let what = format!("table {table}");
        let columns = (|| -> rusqlite::Result<Vec<(String, String, i64)>> {
            let mut stmt = self.conn.prepare(&format!("PRAGMA table_info({table})"))?;
            let rows = stmt.query_map([], |r| Ok((r.get(1)?, r.get(2)?, r.get(5)?)))?;
            rows.collect()
        })()
        .map_err(|e| self.sql_err(&what, e))?;
        if columns.is_empty() {
            return Err(Error::file(
                &self.path,
                format!("no table {table}: not a rosbag2 SQLite bag (it needs tables topics and messages)"),
            ));
        }
        for (name, declared) in want {
            let Some((_, ty, pk)) = columns.iter().find(|c| c.0 == *name) else {
                let names: Vec<_> = columns.iter().map(|c| c.0.as_str()).collect();
                return Err(Error::file(
                    &self.path,
                    format!("table {table} has no column {name} (columns: {})", names.join(", ")),
                ));
            };
            if !ty.eq_ignore_ascii_case(declared) {
                return Err(Error::file(
                    &self.path,
                    format!("column {table}.{name} is declared {ty:?}, expected {declared}"),
                ));
            }
            if *name == "id" && *pk != 1 {
                return Err(Error::file(&self.path, format!("column {table}.id is not the table's primary key")));
            }
        }
        Ok(())
    }

    fn read_topics(&mut self, selection: &BagTopics) -> Result<()> {
        let rows = (|| -> rusqlite::Result<Vec<[Value; 4]>> {
            let mut stmt = self.conn.prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id")?;
            let rows = stmt.query_map([], |r| Ok([r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?]))?;
            rows.collect()
        })()
        .map_err(|e| self.sql_err("table topics", e))?;
        for [id, name, msg_type, encoding] in rows {
            let Value::Integer(id) = id else {
                let msg = format!("table topics: an id is {}, expected an INTEGER", id.data_type());
                return Err(Error::file(&self.path, msg));
            };
            let at_row = |msg: String| Error::file(&self.path, format!("table topics, row id {id}: {msg}"));
            let text = |v: Value, column: &str| match v {
                Value::Text(s) => Ok(s),
                other => Err(at_row(format!("{column} is {}, expected TEXT", other.data_type()))),
            };
            let name = text(name, "name")?;
            let use_ =
                ros2_topic_use(selection, &name, &text(msg_type, "type")?, &text(encoding, "serialization_format")?)
                    .map_err(at_row)?;
            self.topics.insert(id, Topic { name, use_ });
        }
        Ok(())
    }

    /// Reads the next batch of messages; the input has ended when there are none.
    fn fill(&mut self) -> Result<()> {
        let mut stmt = self
            .conn
            .prepare(
                "SELECT id, topic_id, typeof(data), length(data), \
                 CASE WHEN length(data) <= ?2 THEN data END \
                 FROM messages WHERE id > ?1 ORDER BY id LIMIT ?3",
            )
            .map_err(|e| Error::file(&self.path, format!("table messages: SQLite: {e}")))?;
        let path = &self.path;
        let after = self.last_id;
        let sql_err = |e: rusqlite::Error| Error::file(path, format!("table messages, after id {after}: SQLite: {e}"));
        let mut rows = stmt.query((after, MAX_MESSAGE_LEN, BATCH_ROWS)).map_err(sql_err)?;
        let (mut n, mut bytes) = (0, 0);
        while let Some(row) = rows.next().map_err(sql_err)? {
            n += 1;
            let id: i64 = row.get(0).map_err(sql_err)?;
            self.last_id = id;
            let at_row = |msg: String| Error::file(path, format!("table messages, message id {id}: {msg}"));
            let topic_id = match row.get_ref(1).map_err(sql_err)? {
                ValueRef::Integer(t) => t,
                other => return Err(at_row(format!("topic_id is {}, expected an INTEGER", other.data_type()))),
            };
            let data_type: String = row.get(2).map_err(sql_err)?;
            if data_type != "blob" {
                return Err(at_row(format!("data is {}, expected a BLOB", data_type.to_uppercase())));
            }
            let len: i64 = row.get(3).map_err(sql_err)?;
            let data = match row.get_ref(4).map_err(sql_err)? {
                ValueRef::Blob(b) => b,
                _ => return Err(at_row(format!("data of {len} bytes exceeds {MAX_MESSAGE_LEN} bytes (64 MiB)"))),
            };
            let Some(topic) = self.topics.get(&topic_id) else {
                return Err(at_row(format!("topic_id {topic_id} is not in table topics")));
            };
            if topic.use_ == Use::Ignored {
                continue;
            }
            bytes += data.len();
            match self.decoder.decode_cdr(topic.use_, data) {
                Ok(Some(r)) => self.ahead.records.push_back(r),
                Ok(None) => {}
                Err(e) => {
                    return Err(at_row(format!("on {:?}: byte {} of the message: {}", topic.name, e.offset, e.msg)))
                }
            }
            if bytes >= BATCH_BYTES {
                break;
            }
        }
        if n == 0 {
            self.ahead.ended = true;
        }
        Ok(())
    }
}

impl DecodeAhead for Db3Log {
    fn ahead(&mut self) -> &mut Ahead {
        &mut self.ahead
    }
    fn decode_more(&mut self) -> Result<()> {
        self.fill()
    }
}

impl Iterator for Db3Log {
    type Item = Result<LogRecord>;
    fn next(&mut self) -> Option<Self::Item> {
        next_record(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uri_escapes_delimiters_and_keeps_the_path_readable() {
        let uri = immutable_uri(Path::new("/tmp/a b/bag?#%.db3"));
        assert_eq!(uri, "file:/tmp/a%20b/bag%3F%23%25.db3?mode=ro&immutable=1");
    }
}
