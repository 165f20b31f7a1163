//! The performance figures of `docs/design.md` §9 that `slamcorr bench` prints: the SLAM's and
//! the simulator's scans per second, the correction's training time and µs per frame.
//! BENCHMARKS.md records them with their machines.

mod clock;
pub mod correct;
pub mod sim;
pub mod slam;

pub use clock::thread_cpu_s;
