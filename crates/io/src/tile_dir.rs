//! A directory of spilled map tiles: one `TX_TY.lz4` file of opaque bytes per tile (the SLAM's
//! compressed tile format), written atomically; what `slamcorr slam --spill-tiles` keeps under
//! `.tiles` of the run directory being written (itself a temporary directory, removed with it
//! when the run is killed). The directory starts empty, so tiles of an earlier run are never read
//! as this one's, and a tile that should be there and is not is an error saying so.

use std::path::{Path, PathBuf};

use crate::atomic::write_atomic_with;
use crate::{Error, Result};

pub struct TileDir {
    dir: PathBuf,
}

impl TileDir {
    /// Creates `dir` empty (removing what an earlier run left there) and uses it.
    pub fn create(dir: &Path) -> Result<TileDir> {
        let err = |cause| Error::Write { path: dir.to_path_buf(), cause };
        if dir.exists() {
            std::fs::remove_dir_all(dir).map_err(err)?;
        }
        std::fs::create_dir_all(dir).map_err(err)?;
        Ok(TileDir { dir: dir.to_path_buf() })
    }

    fn path(&self, tx: i32, ty: i32) -> PathBuf {
        self.dir.join(format!("{tx}_{ty}.lz4"))
    }

    pub fn put(&self, tx: i32, ty: i32, bytes: &[u8]) -> Result<()> {
        // A fresh directory of this process: no stale temporaries to look for.
        write_atomic_with(&self.path(tx, ty), |w| w.write_all(bytes), false)
    }

    /// A tile put before: its absence means the directory is incomplete (removed under the run).
    pub fn get(&self, tx: i32, ty: i32) -> Result<Vec<u8>> {
        let path = self.path(tx, ty);
        std::fs::read(&path).map_err(|cause| match cause.kind() {
            std::io::ErrorKind::NotFound => Error::file(
                &path,
                format!(
                    "missing: the tile directory {} is incomplete (removed while the SLAM ran?)",
                    self.dir.display()
                ),
            ),
            _ => Error::Read { path: path.clone(), cause },
        })
    }

    pub fn remove(&self, tx: i32, ty: i32) -> Result<()> {
        let path = self.path(tx, ty);
        std::fs::remove_file(&path).map_err(|cause| Error::Write { path, cause })
    }

    /// Removes the directory and every tile in it.
    pub fn remove_all(self) -> Result<()> {
        std::fs::remove_dir_all(&self.dir).map_err(|cause| Error::Write { path: self.dir.clone(), cause })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_round_trip_and_vanish() {
        let root = std::env::temp_dir().join(format!("slamcorr-tiles-{}", std::process::id()));
        let tiles = TileDir::create(&root.join(".tiles")).unwrap();
        tiles.put(-3, 7, b"tile bytes").unwrap();
        assert_eq!(tiles.get(-3, 7).unwrap(), b"tile bytes");
        assert!(root.join(".tiles/-3_7.lz4").is_file());
        tiles.remove(-3, 7).unwrap();
        let e = tiles.get(-3, 7).unwrap_err().to_string();
        assert!(e.contains("-3_7.lz4: missing") && e.contains("incomplete"), "{e}");
        tiles.put(1, 1, b"left by a killed run").unwrap();
        let tiles = TileDir::create(&root.join(".tiles")).unwrap();
        assert!(tiles.get(1, 1).is_err(), "a new tile directory starts empty");
        tiles.remove_all().unwrap();
        assert!(!root.join(".tiles").exists());
        std::fs::remove_dir_all(&root).unwrap();
    }
}
