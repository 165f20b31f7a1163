//! Decompression bombs: a bag chunk or a gzip CARMEN log of a few kB that inflates to a
//! gigabyte is refused after at most the chunk's declared size (itself at most 64 MiB) or one
//! 16 MiB line: exit 2, no panic, the file named. Each run is under a 768 MB address-space limit
//! (`ulimit -v`), so a reader that inflated the bomb would die of a failed allocation instead.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use slamcorr_geom::{Pose2, Scan};
use slamcorr_io::log::bag::Compression;
use slamcorr_io::log::bag_write::encode_bag;
use slamcorr_io::LogRecord;

const GIB: usize = 1 << 30;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slamcorr-hardening-bombs-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// `slamcorr info PATH` under a 768 MB address-space limit; asserts exit 2 within 10 s, no panic,
/// and each of `what` in the message; returns the message.
fn refused(path: &Path, what: &[&str]) -> String {
    let started = Instant::now();
    let script = format!("ulimit -v 786432; exec '{}' info '{}'", env!("CARGO_BIN_EXE_slamcorr"), path.display());
    let out = Command::new("sh").arg("-c").arg(script).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{}: {stderr}", path.display());
    assert!(!stderr.contains("panicked") && !stderr.contains("memory allocation"), "{stderr}");
    assert!(stderr.contains(&path.display().to_string()), "{stderr}");
    for w in what {
        assert!(stderr.contains(w), "{w:?} not in {stderr}");
    }
    assert!(started.elapsed() < Duration::from_secs(10), "took {:?}", started.elapsed());
    stderr
}

fn scan(t: f64) -> LogRecord {
    LogRecord::Scan(Scan {
        stamp_s: t,
        angle_min_rad: -1.5,
        angle_increment_rad: 0.01,
        range_min_m: 0.1,
        range_max_m: 30.0,
        ranges_m: vec![3.0; 300],
        time_offsets_s: None,
        robot_from_sensor: Pose2::identity(),
    })
}

/// `bytes` compressed with `c`, followed by `zeros` zero bytes inside the same stream.
fn compress(c: Compression, bytes: &[u8], zeros: usize) -> Vec<u8> {
    let block = vec![0u8; 1 << 20];
    let feed = |w: &mut dyn Write| {
        w.write_all(bytes).unwrap();
        let mut left = zeros;
        while left > 0 {
            let n = left.min(block.len());
            w.write_all(&block[..n]).unwrap();
            left -= n;
        }
    };
    match c {
        Compression::Lz4 => {
            let mut e = lz4_flex::frame::FrameEncoder::new(Vec::new());
            feed(&mut e);
            e.finish().unwrap()
        }
        Compression::Bz2 => {
            let mut e = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::fast());
            feed(&mut e);
            e.finish().unwrap()
        }
        Compression::None => unreachable!("a bomb is compressed"),
    }
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize
}

/// A one-scan bag whose (first and only) chunk declares `size` uncompressed bytes and holds the
/// real records followed by `zeros` zero bytes, compressed with `c`; the bag's index is shifted
/// to match, so that only the chunk is wrong.
fn bomb_bag(c: Compression, size: Option<usize>, zeros: usize) -> Vec<u8> {
    let bag = encode_bag(&[scan(1.0)], c, 1).unwrap();
    let chunk = 13 + 4096; // the magic, then the bag header record padded to 4096 bytes
    let hlen = u32_at(&bag, chunk);
    let header = &bag[chunk + 4..chunk + 4 + hlen];
    let dlen = u32_at(&bag, chunk + 4 + hlen);
    let data_at = chunk + 8 + hlen;
    let raw_len = {
        let at = header.windows(5).position(|w| w == b"size=").unwrap() + 5;
        u32_at(header, at)
    };
    let raw = match c {
        Compression::Lz4 => {
            let mut out = Vec::new();
            std::io::Read::read_to_end(
                &mut lz4_flex::frame::FrameDecoder::new(&bag[data_at..data_at + dlen]),
                &mut out,
            )
            .unwrap();
            out
        }
        _ => {
            let mut out = Vec::new();
            std::io::Read::read_to_end(&mut bzip2::read::BzDecoder::new(&bag[data_at..data_at + dlen]), &mut out)
                .unwrap();
            out
        }
    };
    assert_eq!(raw.len(), raw_len);
    let data = compress(c, &raw, zeros);
    let mut new_header = header.to_vec();
    let at = new_header.windows(5).position(|w| w == b"size=").unwrap() + 5;
    new_header[at..at + 4].copy_from_slice(&(size.unwrap_or(raw_len) as u32).to_le_bytes());
    let mut out = bag[..chunk].to_vec();
    out.extend_from_slice(&(hlen as u32).to_le_bytes());
    out.extend_from_slice(&new_header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(&data);
    out.extend_from_slice(&bag[data_at + dlen..]);
    // index_pos (in the bag header record) moves by the change of the chunk's length.
    let at = out.windows(10).position(|w| w == b"index_pos=").unwrap() + 10;
    let index_pos = u64::from_le_bytes(out[at..at + 8].try_into().unwrap());
    let moved = index_pos as i64 + data.len() as i64 - dlen as i64;
    out[at..at + 8].copy_from_slice(&(moved as u64).to_le_bytes());
    out
}

#[test]
fn a_chunk_that_declares_a_gigabyte_is_refused_before_inflating() {
    for (c, name) in [(Compression::Lz4, "lz4"), (Compression::Bz2, "bz2")] {
        let path = tmp(&format!("declares-1gib-{name}.bag"));
        std::fs::write(&path, bomb_bag(c, Some(GIB), 64 << 20)).unwrap();
        refused(&path, &[": byte 4109: chunk size 1073741824 exceeds 67108864 bytes"]);
    }
}

#[test]
fn an_lz4_chunk_that_inflates_to_a_gigabyte_stops_at_its_declared_size() {
    let bytes = bomb_bag(Compression::Lz4, None, GIB);
    assert!(bytes.len() < 8 << 20, "{} bytes", bytes.len());
    let path = tmp("inflates-1gib.lz4.bag");
    std::fs::write(&path, &bytes).unwrap();
    refused(&path, &[": byte 4109: corrupt lz4 chunk: decompresses to ", "+ bytes, the header says "]);
    // Declared at the cap: inflated to 64 MiB + 1 byte, then refused.
    let path = tmp("inflates-1gib-declares-64mib.lz4.bag");
    std::fs::write(&path, bomb_bag(Compression::Lz4, Some(64 << 20), GIB)).unwrap();
    refused(&path, &["corrupt lz4 chunk: decompresses to 67108865+ bytes, the header says 67108864"]);
}

#[test]
fn a_bz2_chunk_that_inflates_far_beyond_its_declared_size_stops_there() {
    let bytes = bomb_bag(Compression::Bz2, None, 256 << 20);
    assert!(bytes.len() < 1 << 20, "{} bytes", bytes.len());
    let path = tmp("inflates-256mib.bz2.bag");
    std::fs::write(&path, &bytes).unwrap();
    refused(&path, &[": byte 4109: corrupt bz2 chunk: decompresses to ", "+ bytes, the header says "]);
}

#[test]
fn a_gzip_carmen_log_of_one_endless_line_is_refused_at_16_mib() {
    let path = tmp("endless-line.log.gz");
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(b"FLASER 3 1.0 1.0 1.0").unwrap();
    let spaces = vec![b' '; 1 << 20];
    for _ in 0..1024 {
        e.write_all(&spaces).unwrap();
    }
    std::fs::write(&path, e.finish().unwrap()).unwrap();
    refused(&path, &[":1: line longer than 16777216 bytes"]);
}
