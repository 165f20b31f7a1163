//! NumPy `.npy` arrays (format 1.0, NEP 1 "A simple file format for NumPy arrays"): the magic
//! `\x93NUMPY`, version, a little-endian `u16` header length, an ASCII Python-dict header
//! (`descr`, `fortran_order`, `shape`) padded with spaces to a multiple of 64 bytes and ending in
//! `\n`, then the raw C-order data.
//!
//! Hand-written (60 lines) rather than `ndarray-npy`: slamcorr keeps its arrays as flat `Vec<f32>`
//! and only needs little-endian `f32` (scans, likelihoods) and `f64` matrices; `numpy.load` reads
//! what this writes (checked by `tests/track_dir.rs`, which needs a python with numpy).

use crate::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8] = b"\x93NUMPY";

/// Element types slamcorr stores in `.npy` files.
pub trait NpyElement: Copy {
    const DESCR: &'static str;
    const SIZE: usize;
    fn write_le(self, out: &mut Vec<u8>);
    fn read_le(b: &[u8]) -> Self;
}

impl NpyElement for f32 {
    const DESCR: &'static str = "<f4";
    const SIZE: usize = 4;
    fn write_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn read_le(b: &[u8]) -> Self {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}

impl NpyElement for f64 {
    const DESCR: &'static str = "<f8";
    const SIZE: usize = 8;
    fn write_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn read_le(b: &[u8]) -> Self {
        let mut a = [0u8; 8];
        a.copy_from_slice(&b[..8]);
        f64::from_le_bytes(a)
    }
}

/// The `.npy` 1.0 header of a C-order array of `shape`, padded to a multiple of 64 bytes.
fn header<T: NpyElement>(shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_txt = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut header = format!("{{'descr': '{}', 'fortran_order': False, 'shape': {shape_txt}, }}", T::DESCR);
    let unpadded = MAGIC.len() + 2 + 2 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(MAGIC.len() + 4 + header.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

/// Encodes a C-order array of `shape` (the product of `shape` must equal `data.len()`).
pub fn encode<T: NpyElement>(shape: &[usize], data: &[T]) -> Vec<u8> {
    assert_eq!(shape.iter().product::<usize>(), data.len(), "npy shape {shape:?} does not match {} values", data.len());
    let mut out = header::<T>(shape);
    out.reserve(data.len() * T::SIZE);
    for &v in data {
        v.write_le(&mut out);
    }
    out
}

/// A `rows × cols` array written row by row to a temporary sibling of its path and renamed into
/// place by [`StreamWriter::finish`] once every row is there, so that memory stays flat however
/// many rows there are and an interrupted run leaves no half-written array under the final name.
pub struct StreamWriter<T: NpyElement> {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
    rows: usize,
    cols: usize,
    written: usize,
    buf: Vec<u8>,
    _element: std::marker::PhantomData<T>,
}

impl<T: NpyElement> StreamWriter<T> {
    pub fn create(path: &Path, rows: usize, cols: usize) -> Result<StreamWriter<T>> {
        let tmp = crate::atomic::temp_path(path);
        let err = |cause| Error::Write { path: path.to_path_buf(), cause };
        let file = std::fs::File::create(&tmp).map_err(err)?;
        let mut out = std::io::BufWriter::with_capacity(1 << 20, file);
        out.write_all(&header::<T>(&[rows, cols])).map_err(err)?;
        Ok(StreamWriter {
            path: path.to_path_buf(),
            tmp,
            out: Some(out),
            rows,
            cols,
            written: 0,
            buf: Vec::with_capacity(cols * T::SIZE),
            _element: std::marker::PhantomData,
        })
    }

    /// Appends one row of `cols` values.
    pub fn row(&mut self, values: &[T]) -> Result<()> {
        assert_eq!(values.len(), self.cols, "npy row of {} values for {} columns", values.len(), self.cols);
        assert!(self.written < self.rows, "more than the {} declared npy rows", self.rows);
        self.buf.clear();
        for &v in values {
            v.write_le(&mut self.buf);
        }
        let out = self.out.as_mut().expect("open until finish");
        out.write_all(&self.buf).map_err(|cause| Error::Write { path: self.path.clone(), cause })?;
        self.written += 1;
        Ok(())
    }

    /// Flushes, syncs and renames the array into place; every declared row must have been written.
    pub fn finish(mut self) -> Result<()> {
        assert_eq!(self.written, self.rows, "npy stream closed after {} of {} rows", self.written, self.rows);
        let err = |cause| Error::Write { path: self.path.clone(), cause };
        let out = self.out.take().expect("open until finish");
        let file = out.into_inner().map_err(|e| err(e.into_error()))?;
        file.sync_all().map_err(err)?;
        std::fs::rename(&self.tmp, &self.path).map_err(err)
    }
}

impl<T: NpyElement> Drop for StreamWriter<T> {
    /// A stream dropped before [`StreamWriter::finish`] (an error upstream) removes its temporary file.
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes an array atomically.
pub fn write<T: NpyElement>(path: &Path, shape: &[usize], data: &[T]) -> Result<()> {
    crate::write_bytes_atomic(path, &encode(shape, data))
}

/// Decodes an array of element type `T`; returns its shape and data. `path` names it in errors.
pub fn decode<T: NpyElement>(bytes: &[u8], path: &Path) -> Result<(Vec<usize>, Vec<T>)> {
    let err = |offset: u64, msg: String| Error::offset(path, offset, msg);
    if !bytes.starts_with(MAGIC) || bytes.len() < 10 {
        return Err(err(0, "not a .npy file (no \\x93NUMPY magic)".into()));
    }
    let (hlen, hstart) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(err(6, format!("unsupported .npy version {v}"))),
    };
    let header = bytes
        .get(hstart..hstart.saturating_add(hlen))
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| err(8, format!("header of {hlen} bytes is cut short or not text")))?;
    let value_of = |key: &str| -> Option<&str> {
        let at = header.find(&format!("'{key}'"))? + key.len() + 2;
        Some(header[at..].trim_start().strip_prefix(':')?.trim_start())
    };
    let descr = value_of("descr").ok_or_else(|| err(hstart as u64, "header has no 'descr'".into()))?;
    if !descr.starts_with(&format!("'{}'", T::DESCR)) {
        let shown: String = descr.chars().take_while(|&c| c != ',').collect();
        return Err(err(hstart as u64, format!("dtype {shown}, expected '{}'", T::DESCR)));
    }
    if value_of("fortran_order").is_none_or(|v| !v.starts_with("False")) {
        return Err(err(hstart as u64, "only C-order arrays are read (fortran_order must be False)".into()));
    }
    let shape_txt = value_of("shape")
        .and_then(|v| v.strip_prefix('('))
        .and_then(|v| v.split(')').next())
        .ok_or_else(|| err(hstart as u64, "header has no 'shape' tuple".into()))?;
    let shape: Vec<usize> = shape_txt
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().map_err(|_| err(hstart as u64, format!("shape entry {s:?} is not a count"))))
        .collect::<Result<_>>()?;
    let count = shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .ok_or_else(|| err(hstart as u64, "shape overflows".into()))?;
    let data = &bytes[hstart + hlen..];
    if data.len() as u128 != count as u128 * T::SIZE as u128 {
        return Err(err(
            (hstart + hlen) as u64,
            format!(
                "shape {shape:?} needs {} data bytes, the file has {}",
                count as u128 * T::SIZE as u128,
                data.len()
            ),
        ));
    }
    Ok((shape, data.chunks_exact(T::SIZE).map(T::read_le).collect()))
}

/// Reads an array of element type `T`.
pub fn read<T: NpyElement>(path: &Path) -> Result<(Vec<usize>, Vec<T>)> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read { path: path.to_path_buf(), cause: source })?;
    decode(&bytes, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_padded_to_64_and_round_trips() {
        let data = [1.0f32, -2.5, 3.25, 0.0, f32::INFINITY, 7.0];
        let bytes = encode(&[2, 3], &data);
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        assert_eq!(bytes[10 + hlen - 1], b'\n');
        assert!(std::str::from_utf8(&bytes[10..10 + hlen])
            .unwrap()
            .starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }"));
        let (shape, back) = decode::<f32>(&bytes, Path::new("a.npy")).unwrap();
        assert_eq!(shape, [2, 3]);
        assert_eq!(back, data);
        let (shape, _) = decode::<f64>(&encode(&[4], &[0.5f64; 4]), Path::new("b.npy")).unwrap();
        assert_eq!(shape, [4]);
    }

    #[test]
    fn wrong_dtype_and_short_data_are_errors() {
        let bytes = encode(&[3], &[1.0f64, 2.0, 3.0]);
        let e = decode::<f32>(&bytes, Path::new("x.npy")).unwrap_err().to_string();
        assert!(e.contains("x.npy: byte 10: dtype '<f8', expected '<f4'"), "{e}");
        let bytes = encode(&[3], &[1.0f32, 2.0, 3.0]);
        let e = decode::<f32>(&bytes[..bytes.len() - 1], Path::new("x.npy")).unwrap_err().to_string();
        assert!(e.contains("needs 12 data bytes, the file has 11"), "{e}");
    }

    #[test]
    fn a_streamed_array_equals_the_encoded_one_and_a_dropped_stream_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("slamcorr-npy-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("l.npy");
        let data = [0.25f32, 0.75, 0.5, 0.5, 1.0, 0.0];
        let mut w = StreamWriter::<f32>::create(&path, 3, 2).unwrap();
        for row in data.chunks(2) {
            w.row(row).unwrap();
        }
        assert!(!path.exists(), "the array appears only when finished");
        w.finish().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), encode(&[3, 2], &data));
        let dropped = dir.join("dropped.npy");
        let mut w = StreamWriter::<f32>::create(&dropped, 3, 2).unwrap();
        w.row(&data[..2]).unwrap();
        drop(w);
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, vec![std::ffi::OsString::from("l.npy")]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
