//! The stage cache of the study: every simulated track, SLAM run and model lives in its own
//! directory with a `stage.json` holding the key of its inputs and configuration (a hash of the
//! stage's settings and of its upstream keys) and a readable description. A stage is redone only
//! when its key changed, or when forced.
//!
//! Complete or recognisably incomplete: a stage being redone loses its `stage.json` first
//! ([`unmark`]) and gets it back last ([`mark`]), after its outputs; a track or SLAM run
//! directory also appears whole, with its `manifest.toml` (`slamcorr_io::OutputDir`), and a stage
//! whose directory no longer matches its manifest is not current. A killed run thus leaves every
//! stage either current or redone by the next run.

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

const STAGE_FILE: &str = "stage.json";

/// True when `dir/stage.json` holds `key` and `dir` matches its manifest, if it has one (the
/// stage's outputs are current).
pub fn cached(dir: &Path, key: &str) -> bool {
    std::fs::read_to_string(dir.join(STAGE_FILE))
        .ok()
        .and_then(|t| serde_json::from_str::<StageFile>(&t).ok())
        .is_some_and(|s| s.key == key)
        && slamcorr_io::check_manifest(dir).is_ok()
}

/// Removes `dir/stage.json` before the stage's outputs are rewritten: until [`mark`], the stage
/// is not current, whatever a kill leaves.
pub fn unmark(dir: &Path) -> Result<()> {
    remove_if_present(&dir.join(STAGE_FILE))
}

/// Removes a file of the experiment directory, if it is there.
pub fn remove_if_present(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(crate::Error::Failed(format!("removing {}: {e}", path.display())))
        }
        _ => Ok(()),
    }
}

/// Marks `dir`'s outputs as those of `key` (written last, after the outputs).
pub fn mark(dir: &Path, key: &str, description: &str) -> Result<()> {
    let file = StageFile { key: key.into(), description: description.into() };
    crate::json::write_pretty(&dir.join(STAGE_FILE), &file)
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
        // A directory that no longer matches its manifest is not current.
        std::fs::write(dir.join("out.txt"), "12345").unwrap();
        slamcorr_io::write_manifest(&dir, &["out.txt".to_string()]).unwrap();
        assert!(cached(&dir, "k1"));
        std::fs::write(dir.join("out.txt"), "1234").unwrap();
        assert!(!cached(&dir, "k1"));
        unmark(&dir).unwrap();
        unmark(&dir).unwrap();
        assert!(!dir.join("stage.json").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
