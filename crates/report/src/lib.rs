//! Figures (and, later, the tables) of slamcorr reports: the trajectory overlays of the paper's
//! Figures 5/6 and the error histograms of its Figure 7.
//!
//! Figures are rendered in memory and returned as PNG bytes; writing them is the caller's job
//! (only `io` and `cli` touch files). Text uses DejaVu Sans, embedded in the binary, so no system
//! font library is needed.
//!
//! ```
//! use slamcorr_report::{path_figure, PathSeries};
//!
//! let gt = PathSeries { name: "ground truth".into(), points: vec![(0.0, 0.0), (10.0, 1.0), (20.0, 5.0)] };
//! let png = path_figure("KITTI 08", &[gt]).unwrap();
//! assert_eq!(&png[1..4], b"PNG");
//! ```

mod figures;

pub use figures::{histogram_figure, path_figure, HistogramPanel, HistogramSeries, PathSeries};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot draw figure {title:?}: {msg}")]
    Draw { title: String, msg: String },
    #[error("figure {title:?} has no data")]
    Empty { title: String },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
