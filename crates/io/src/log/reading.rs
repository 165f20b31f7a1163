//! Opening and reading the files of a log, with errors that name the file.

use super::record::LogRecord;
use crate::{Error, Result};
use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

pub(crate) fn open(path: &Path) -> Result<File> {
    File::open(path).map_err(|source| read_err(path, source))
}

pub(crate) fn open_buffered(path: &Path) -> Result<BufReader<File>> {
    Ok(BufReader::with_capacity(1 << 16, open(path)?))
}

pub(crate) fn read_err(path: &Path, source: std::io::Error) -> Error {
    Error::Read { path: path.to_path_buf(), cause: source }
}

/// Reads until `buf` is full or the input ends; returns the byte count.
pub(crate) fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// The storage file of a rosbag2 directory (its one `.mcap` or `.db3` file), or `path` itself
/// when it is not a directory. A split bag (several storage files) is refused.
pub(crate) fn rosbag2_storage_file(path: &Path) -> Result<PathBuf> {
    if !path.is_dir() {
        return Ok(path.to_path_buf());
    }
    let entries = std::fs::read_dir(path).map_err(|e| read_err(path, e))?;
    let mut files = Vec::new();
    for entry in entries {
        let p = entry.map_err(|e| read_err(path, e))?.path();
        if p.extension().is_some_and(|e| e == "mcap" || e == "db3") {
            files.push(p);
        }
    }
    files.sort();
    match files.len() {
        1 => Ok(files.remove(0)),
        0 => Err(Error::file(path, "rosbag2 directory without a storage file (.mcap or .db3)")),
        n => Err(Error::file(
            path,
            format!("rosbag2 directory with {n} storage files (a split bag): not supported, give one file"),
        )),
    }
}

/// The records a reader has decoded ahead of its caller (a line's, a chunk's or a batch's
/// worth), and whether its input has ended.
#[derive(Debug, Default)]
pub(crate) struct Ahead {
    pub records: VecDeque<LogRecord>,
    pub ended: bool,
}

/// A log reader that decodes ahead; [`next_record`] is its `Iterator::next`.
pub(crate) trait DecodeAhead {
    fn ahead(&mut self) -> &mut Ahead;
    /// Decodes more of the input into [`Ahead::records`] (maybe nothing: a comment line, a
    /// message on an unselected topic), or sets [`Ahead::ended`] at its end.
    fn decode_more(&mut self) -> Result<()>;
}

/// The next record of a reader that decodes ahead. The first error ends the reading: what was
/// decoded with it but not yet returned is dropped, and every later call returns `None`.
pub(crate) fn next_record(reader: &mut impl DecodeAhead) -> Option<Result<LogRecord>> {
    loop {
        let ahead = reader.ahead();
        if let Some(record) = ahead.records.pop_front() {
            return Some(Ok(record));
        }
        if ahead.ended {
            return None;
        }
        if let Err(e) = reader.decode_more() {
            let ahead = reader.ahead();
            ahead.ended = true;
            ahead.records.clear();
            return Some(Err(e));
        }
    }
}
