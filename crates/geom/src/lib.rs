//! SE(2) geometry for slamcorr: the pose algebra of docs/design.md §3 and timestamped trajectories.
//!
//! Everything in the project that composes poses goes through [`Pose2`], so the sign conventions
//! of the paper's equations 1–3 live in one place:
//!
//! - `a ⊕ b` ([`Pose2::compose`]): `b` expressed in `a`'s frame, i.e. `world_from_b =
//!   world_from_a ⊕ a_from_b`.
//! - `a ⊖ b` ([`Pose2::relative_to`]): `b⁻¹ ⊕ a`, the pose `a` seen from `b`.
//! - The displacement at frame t is `δ_t = x_t ⊖ x_{t−1}` ([`Trajectory::displacements`]);
//!   [`Pose2::lin`] and [`Pose2::rot`] split it into signed travelled distance and turn.
//!
//! [`CandidateLayout`] is the candidate set of a likelihood SLAM, shared by the SLAM, the run
//! directory and the correction models.
//!
//! [`SplitMix64`] is the one seeded generator of the workspace.
//!
//! Angles are radians wrapped to (−π, π] ([`wrap_angle`]); positions are metres; [`units`] holds the
//! centimetre and degree factors of the reports.
//!
//! ```
//! use slamcorr_geom::{Pose2, Trajectory};
//!
//! let world_from_a = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
//! let a_from_b = Pose2::new(1.0, 0.0, 0.0);
//! let world_from_b = world_from_a.compose(&a_from_b);
//! assert!((world_from_b.x - 1.0).abs() < 1e-12 && (world_from_b.y - 3.0).abs() < 1e-12);
//! // ⊖ undoes ⊕: (a ⊕ b) ⊖ a = b
//! let back = world_from_b.relative_to(&world_from_a);
//! assert!((back.x - 1.0).abs() < 1e-12 && back.y.abs() < 1e-12);
//!
//! let traj = Trajectory::from_poses(vec![Pose2::identity(), Pose2::new(0.5, 0.0, 0.1)]);
//! let deltas = traj.displacements();
//! assert_eq!(deltas.len(), 1);
//! assert!((deltas[0].lin() - 0.5).abs() < 1e-12);
//! ```

mod candidates;
mod pose;
pub mod rng;
mod scan;
mod trajectory;
pub mod units;

pub use candidates::{CandidateLayout, CandidateOrder, Likelihoods, NotSymmetric};
pub use pose::{wrap_angle, Pose2};
pub use rng::SplitMix64;
pub use scan::{Odometry, Relation, Scan};
pub use trajectory::Trajectory;
