//! The model file reader (safetensors, its JSON metadata, the checksum, the shapes) on arbitrary
//! bytes: a model that writes back and reads again, or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_learn::Model;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = Model::from_bytes(data) {
        let bytes = model.to_bytes().expect("a model that was read can be written");
        Model::from_bytes(&bytes).expect("a model that was written can be read");
    }
});
