//! The ROS1 bag reader (record framing, headers, chunk decompression, index checks, message
//! decoding) on arbitrary bytes: records or an error with a byte offset, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::log::bag::{BagLog, BagTopics};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let topics = BagTopics::default();
    let Ok(log) = BagLog::from_reader(data, Path::new("fuzz.bag"), data.len() as u64, &topics) else { return };
    for record in log.take(100_000) {
        if let Err(e) = record {
            let msg = e.to_string();
            assert!(msg.starts_with("fuzz.bag"), "{msg}");
            break;
        }
    }
});
