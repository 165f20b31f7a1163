//! Figures, tables and the report of a slamcorr experiment (docs/design.md §7): the trajectory overlays
//! of the paper's Figures 5/6 ([`path_figure`]), the frame-error histograms of its Figure 7
//! ([`frame_error_figure`]), the likelihood panels of its Figure 3, the calibration of a
//! correction's spread ([`spread_figure`]), the error tables of its
//! Tables II–V and VII with the paper's own numbers beside ours ([`paper`]), and `report.md`
//! ([`render_report`]) from the serde data of `results.json` ([`Results`]: one
//! `slamcorr_metrics::Evaluation` per track and module, SI units; converted to centimetres and
//! degrees only when printed).
//!
//! Everything is rendered in memory, returned as PNG bytes or strings; writing them is the
//! caller's job (only `io` and `cli` touch files). Text uses DejaVu Sans, embedded in the binary,
//! so no system font library is needed.
//!
//! ```
//! use slamcorr_report::{path_figure, render_report, PathSeries, Results};
//!
//! let gt = PathSeries { name: "ground truth".into(), points: vec![(0.0, 0.0), (10.0, 1.0), (20.0, 5.0)] };
//! let png = path_figure("KITTI 08", &[gt]).unwrap();
//! assert_eq!(&png[1..4], b"PNG");
//! let md = render_report(&Results { scale: "quick".into(), ..Results::default() });
//! assert!(md.starts_with("# slamcorr experiment (quick scale"));
//! ```

mod error_figure;
mod figures;
mod heading_figure;
mod likelihood;
mod map;
mod markdown;
pub mod paper;
mod results;
mod spread_figure;

pub use error_figure::frame_error_figure;
pub use figures::{histogram_figure, path_figure, HistogramPanel, HistogramSeries, PathSeries};
pub use heading_figure::{heading_curves, heading_figure};
pub use likelihood::{likelihood_figure, LikelihoodPanel};
pub use map::{map_figure, OccupancyImage};
pub use markdown::{block_cells, block_values, cell, render_report};
pub use results::{
    Module, Parameters, RealLog, RealScores, RelationScores, Results, Section, SpreadByTrack, TrackInfo,
    RESULTS_FORMAT_VERSION,
};
pub use spread_figure::spread_figure;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot draw figure {title:?}: {msg}")]
    Draw { title: String, msg: String },
    #[error("figure {title:?} has no data")]
    Empty { title: String },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
