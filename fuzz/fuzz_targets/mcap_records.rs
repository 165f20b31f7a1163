//! The ROS 2 MCAP reader (record framing, schemas and channels, chunks and their lz4 / zstd
//! decompression with sizes and CRCs, statistics, CDR message decoding) on arbitrary bytes:
//! records or an error that names the file, never a panic. Seeds: rosbags-written bags cut to
//! their first messages (uncompressed and zstd chunks).
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::log::bag::BagTopics;
use slamcorr_io::log::mcap::McapLog;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let named = |e: slamcorr_io::Error| {
        let msg = e.to_string();
        assert!(msg.starts_with("fuzz.mcap"), "{msg}");
    };
    let log = match McapLog::from_reader(data, Path::new("fuzz.mcap"), data.len() as u64, &BagTopics::default()) {
        Ok(log) => log,
        Err(e) => return named(e),
    };
    for record in log.take(100_000) {
        if let Err(e) = record {
            named(e);
            break;
        }
    }
});
