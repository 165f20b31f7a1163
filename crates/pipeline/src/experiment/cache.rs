//! The stage cache of the study: every simulated track, SLAM run and model lives in its own
//! directory with a `stage.json` holding the key of its inputs and configuration (a hash of the
//! stage's settings and of its upstream keys) and a readable description. A stage is redone only
//! when its key changed, or when forced.

use std::path::Path;

use crate::Result;

/// FNV-1a 64 of a stage description: the cache key, stable across runs, machines and versions of
/// Rust (std's hashers are not).
pub fn key_of(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[derive(serde::Serialize, serde::Deserialize)]
struct StageFile {
    key: String,
    description: String,
}

/// True when `dir/stage.json` holds `key` (the stage's outputs are current).
pub fn cached(dir: &Path, key: &str) -> bool {
    std::fs::read_to_string(dir.join("stage.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<StageFile>(&t).ok())
        .is_some_and(|s| s.key == key)
}

/// Marks `dir`'s outputs as those of `key` (written last, after the outputs).
pub fn mark(dir: &Path, key: &str, description: &str) -> Result<()> {
    let file = StageFile { key: key.into(), description: description.into() };
    crate::json::write_pretty(&dir.join("stage.json"), &file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_of_known_strings_and_marks_round_trip() {
        // FNV-1a 64 test vectors (Fowler, Noll, Vo): "" and "a".
        assert_eq!(key_of(""), "cbf29ce484222325");
        assert_eq!(key_of("a"), "af63dc4c8601ec8c");
        let dir = std::env::temp_dir().join(format!("slamcorr-cache-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert!(!cached(&dir, "k1"));
        mark(&dir, "k1", "a stage").unwrap();
        assert!(cached(&dir, "k1"));
        assert!(!cached(&dir, "k2"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
