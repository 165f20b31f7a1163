//! Opening and reading the files of a log, with errors that name the file.

use crate::{Error, Result};
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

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
