//! The `slamcorr` Python package (PyO3 + maturin, one abi3 wheel): numpy in and out, the library
//! crates behind it. It converts and checks Python values and calls `slamcorr-io`,
//! `slamcorr-slam`, `slamcorr-learn` and `slamcorr-pipeline`; no algorithm and no file I/O of its own.
//!
//! - [`log`]: `read_log(path, ...) -> Log` (scans as a (frames, beams) float32 array, stamps, odometry);
//! - [`slam`]: `Slam(config)`, `.process(scan, stamp, odometry, ...)`, `.run(log)` (`slamcorr slam`'s numbers);
//! - [`correct`]: `Model.load(path)`, `Corrector(model).push(pose)`, `correct(model, trajectory)`;
//! - [`evaluate`]: `evaluate(gt, est, corrected)`, the dict of `slamcorr eval --json`;
//! - [`trajectory`]: `Trajectory` (stamps and poses, TUM / KITTI / CSV files).
//!
//! Bad input from Python (a wrong dtype or shape, NaN, a non-contiguous array, a bad file) is a
//! `ValueError` with the CLI's message; nothing panics across the FFI boundary (every check
//! returns an error: [`arrays`]).

mod arrays;
mod correct;
mod error;
mod evaluate;
mod log;
mod slam;
mod trajectory;

use pyo3::prelude::*;

/// Which copy of the numeric kernels the correction runs on this machine: `avx512`, `avx2` or
/// `portable` (the same bits at every level; `SLAMCORR_SIMD=avx2` or `portable` caps it).
#[pyfunction]
fn simd_level() -> &'static str {
    slamcorr_learn::simd_level()
}

#[pymodule]
fn _slamcorr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<trajectory::Trajectory>()?;
    m.add_class::<log::Log>()?;
    m.add_class::<slam::Slam>()?;
    m.add_class::<correct::Model>()?;
    m.add_class::<correct::Corrector>()?;
    m.add_function(wrap_pyfunction!(log::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(correct::correct, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(simd_level, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
