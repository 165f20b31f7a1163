//! A directory of spilled map tiles: one `TX_TY.lz4` file of opaque bytes per tile (the SLAM's
//! compressed tile format), written atomically; what `slamcorr slam --spill-tiles` keeps under
//! `OUT/.tiles` while it runs.

use std::path::{Path, PathBuf};

use crate::{write_bytes_atomic, Error, Result};

pub struct TileDir {
    dir: PathBuf,
}

impl TileDir {
    /// Creates (if missing) and uses `dir`.
    pub fn create(dir: &Path) -> Result<TileDir> {
        std::fs::create_dir_all(dir).map_err(|cause| Error::Write { path: dir.to_path_buf(), cause })?;
        Ok(TileDir { dir: dir.to_path_buf() })
    }

    fn path(&self, tx: i32, ty: i32) -> PathBuf {
        self.dir.join(format!("{tx}_{ty}.lz4"))
    }

    pub fn put(&self, tx: i32, ty: i32, bytes: &[u8]) -> Result<()> {
        write_bytes_atomic(&self.path(tx, ty), bytes)
    }

    pub fn get(&self, tx: i32, ty: i32) -> Result<Vec<u8>> {
        let path = self.path(tx, ty);
        std::fs::read(&path).map_err(|cause| Error::Read { path, cause })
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
        assert!(tiles.get(-3, 7).unwrap_err().to_string().contains("-3_7.lz4"));
        tiles.remove_all().unwrap();
        assert!(!root.join(".tiles").exists());
        std::fs::remove_dir_all(&root).unwrap();
    }
}
