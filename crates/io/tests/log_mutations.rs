//! A seeded, stable-Rust complement to the cargo-fuzz targets (`fuzz/`): thousands of mutations
//! of real inputs through the bag reader and the CARMEN line parser must give records or an
//! error naming the input — never a panic, never an error without a location.

use slamcorr_io::log::bag::{BagLog, BagTopics};
use slamcorr_io::log::carmen::{parse_line, CarmenOptions};
use std::path::Path;

/// SplitMix64 (Steele et al. 2014): a tiny seeded generator, enough to pick mutations.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn mutate(rng: &mut SplitMix, input: &[u8]) -> Vec<u8> {
    let mut v = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        match rng.below(4) {
            0 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] = rng.next() as u8;
            }
            1 if !v.is_empty() => v.truncate(rng.below(v.len())),
            2 if !v.is_empty() => {
                // Overwrite a little-endian u32 (a length field, often).
                let i = rng.below(v.len().saturating_sub(4).max(1));
                let x = [0u32, 1, 0xffff_ffff, rng.next() as u32, 4096][rng.below(5)];
                for (k, b) in x.to_le_bytes().iter().enumerate() {
                    if let Some(slot) = v.get_mut(i + k) {
                        *slot = *b;
                    }
                }
            }
            _ => {
                let i = rng.below(v.len() + 1);
                v.insert(i, rng.next() as u8);
            }
        }
    }
    v
}

#[test]
fn mutated_bags_never_panic_and_every_error_has_an_offset() {
    let fixtures = ["rosbags_lz4.bag", "rosbags_bz2.bag"];
    let mut rng = SplitMix(20261214);
    let (mut ok, mut errors) = (0, 0);
    for name in fixtures {
        let bytes = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)).unwrap();
        for _ in 0..1500 {
            let m = mutate(&mut rng, &bytes);
            let result = BagLog::from_reader(&m[..], Path::new("m.bag"), m.len() as u64, &BagTopics::default())
                .and_then(|log| log.collect::<Result<Vec<_>, _>>());
            match result {
                Ok(_) => ok += 1,
                Err(e) => {
                    let msg = e.to_string();
                    assert!(msg.starts_with("m.bag: byte "), "{msg}");
                    errors += 1;
                }
            }
        }
    }
    // Most mutations must be caught (CRCs, lengths, index counts); some hit ignored bytes.
    assert!(errors > 2 * ok, "{errors} errors, {ok} accepted");
}

#[test]
fn mutated_carmen_lines_never_panic() {
    let clf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/freiburg/carmen/mit-csail.clf");
    let text = std::fs::read_to_string(&clf).unwrap_or_else(|e| panic!("shared data missing: {}: {e}", clf.display()));
    let line = text.lines().find(|l| l.starts_with("FLASER")).unwrap().as_bytes().to_vec();
    let extra = [
        b"ODOM 1 2 3 0.1 0.2 0 5.5 h 5.5".to_vec(),
        b"ROBOTLASER1 0 -1.57 3.14 0.0174 80 0.01 0 3 1 2 3 0 0 0 0 0 0 0 0 0 0 0 0 9.5 h 9.5".to_vec(),
    ];
    let mut rng = SplitMix(7);
    let opts = CarmenOptions::default();
    let mut parsed = 0;
    for seed in std::iter::once(&line).chain(&extra) {
        for _ in 0..3000 {
            let m = mutate(&mut rng, seed);
            let Ok(s) = std::str::from_utf8(&m) else { continue };
            for l in s.lines() {
                if parse_line(l, &opts).is_ok() {
                    parsed += 1;
                }
            }
        }
    }
    assert!(parsed > 0, "some mutations (in-range digits) still parse");
}
