//! The `.npy` decoder (magic, version, header dict, shape, payload size) on arbitrary bytes, as
//! f32 and as f64: an array whose shape matches its data, or an error naming the file, never a
//! panic or an allocation the file's size does not back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::npy;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.npy");
    match npy::decode::<f32>(data, path) {
        Ok((shape, values)) => assert_eq!(shape.iter().product::<usize>(), values.len()),
        Err(e) => assert!(e.to_string().starts_with("fuzz.npy"), "{e}"),
    }
    match npy::decode::<f64>(data, path) {
        Ok((shape, values)) => assert_eq!(shape.iter().product::<usize>(), values.len()),
        Err(e) => assert!(e.to_string().starts_with("fuzz.npy"), "{e}"),
    }
});
