//! Storage of the map tiles outside the in-memory window (docs/design.md §4.5, PML-SLAM's map manager).
//!
//! A tile leaving the window is encoded ([`encode_tile`]: its log-odds, little-endian `i16`,
//! LZ4-compressed with `lz4_flex`, which packs the long runs of unknown / saturated cells of an
//! occupancy grid tightly) and handed to a [`TileStore`]; it is taken back and decoded when the
//! vehicle returns. [`MemoryStore`] keeps the compressed bytes in memory; a program that wants
//! memory strictly flat on an unbounded drive implements [`TileStore`] over files (this crate does
//! no I/O).

use std::collections::BTreeMap;

use crate::error::{Error, Result};

/// World index of a tile: tile `(tx, ty)` covers cells `tx·T .. (tx+1)·T` in x (and so in y).
pub type TileKey = (i32, i32);

/// Where evicted tiles go. Implementations must return exactly the bytes they were given.
pub trait TileStore: Send {
    /// Keeps the encoded tile (replacing any earlier version).
    fn put(&mut self, key: TileKey, bytes: Vec<u8>) -> std::result::Result<(), String>;
    /// Removes and returns the encoded tile, if stored.
    fn take(&mut self, key: TileKey) -> std::result::Result<Option<Vec<u8>>, String>;
    /// Returns a copy of the encoded tile without removing it.
    fn get(&self, key: TileKey) -> std::result::Result<Option<Vec<u8>>, String>;
    /// The stored keys, sorted.
    fn keys(&self) -> Vec<TileKey>;
    /// Bytes held in memory by the store (for the memory figures).
    fn bytes_in_memory(&self) -> usize;
}

/// The default store: compressed tiles in a sorted map in memory.
#[derive(Default, Debug)]
pub struct MemoryStore {
    tiles: BTreeMap<TileKey, Vec<u8>>,
    bytes: usize,
}

impl TileStore for MemoryStore {
    fn put(&mut self, key: TileKey, bytes: Vec<u8>) -> std::result::Result<(), String> {
        self.bytes += bytes.len();
        if let Some(old) = self.tiles.insert(key, bytes) {
            self.bytes -= old.len();
        }
        Ok(())
    }

    fn take(&mut self, key: TileKey) -> std::result::Result<Option<Vec<u8>>, String> {
        let t = self.tiles.remove(&key);
        if let Some(b) = &t {
            self.bytes -= b.len();
        }
        Ok(t)
    }

    fn get(&self, key: TileKey) -> std::result::Result<Option<Vec<u8>>, String> {
        Ok(self.tiles.get(&key).cloned())
    }

    fn keys(&self) -> Vec<TileKey> {
        self.tiles.keys().copied().collect()
    }

    fn bytes_in_memory(&self) -> usize {
        self.bytes + self.tiles.len() * std::mem::size_of::<(TileKey, Vec<u8>)>()
    }
}

/// Encodes `T × T` log-odds (row-major) as LZ4-compressed little-endian `i16`.
pub fn encode_tile(log_odds: &[i16]) -> Vec<u8> {
    let mut raw = Vec::with_capacity(log_odds.len() * 2);
    for v in log_odds {
        raw.extend_from_slice(&v.to_le_bytes());
    }
    lz4_flex::block::compress_prepend_size(&raw)
}

/// Decodes a tile written by [`encode_tile`] into `out` (its length is the expected cell count).
pub fn decode_tile(key: TileKey, bytes: &[u8], out: &mut [i16]) -> Result<()> {
    let bad = |msg: String| Error::BadTile { tx: key.0, ty: key.1, msg };
    let raw = lz4_flex::block::decompress_size_prepended(bytes).map_err(|e| bad(format!("LZ4: {e}")))?;
    if raw.len() != out.len() * 2 {
        return Err(bad(format!("{} bytes, expected {}", raw.len(), out.len() * 2)));
    }
    for (o, c) in out.iter_mut().zip(raw.chunks_exact(2)) {
        *o = i16::from_le_bytes([c[0], c[1]]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_round_trip_and_the_store_counts_bytes() {
        let tile: Vec<i16> = (0..64 * 64)
            .map(|i| {
                if i % 97 == 0 {
                    3500
                } else if i % 5 == 0 {
                    -400
                } else {
                    0
                }
            })
            .collect();
        let bytes = encode_tile(&tile);
        assert!(bytes.len() < tile.len() * 2 / 3, "compressed {} of {}", bytes.len(), tile.len() * 2);
        let mut store = MemoryStore::default();
        store.put((3, -2), bytes.clone()).unwrap();
        assert_eq!(store.keys(), vec![(3, -2)]);
        assert!(store.bytes_in_memory() >= bytes.len());
        let back = store.take((3, -2)).unwrap().unwrap();
        let mut out = vec![0i16; 64 * 64];
        decode_tile((3, -2), &back, &mut out).unwrap();
        assert_eq!(out, tile);
        assert_eq!(store.take((3, -2)).unwrap(), None);
        assert_eq!(store.bytes, 0);
    }

    #[test]
    fn a_corrupted_tile_is_an_error_not_a_panic() {
        let mut out = vec![0i16; 16];
        let err = decode_tile((1, 2), &[7, 0, 0, 0, 1, 2], &mut out).unwrap_err();
        assert!(err.to_string().contains("(1, 2)"), "{err}");
        let short = encode_tile(&[1, 2, 3]);
        assert!(decode_tile((0, 0), &short, &mut out).is_err());
    }
}
