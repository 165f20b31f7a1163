//! The Freiburg relations parser on arbitrary text: finite relations, or an error naming the
//! file, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::relations::parse_relations;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match parse_relations(text, Path::new("fuzz.relations")) {
        Ok(rels) => assert!(rels.iter().all(|r| {
            r.t1_s.is_finite()
                && r.t2_s.is_finite()
                && r.delta.x.is_finite()
                && r.delta.y.is_finite()
                && r.delta.theta.is_finite()
        })),
        Err(e) => assert!(e.to_string().starts_with("fuzz.relations"), "{e}"),
    }
});
