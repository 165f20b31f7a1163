//! KITTI raw (todo).
