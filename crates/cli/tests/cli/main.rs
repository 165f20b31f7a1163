//! The command-line tests, one module per concern, in one test binary: one link instead of twenty,
//! and `cargo test` runs them two at a time (a test that waits on pip or a child process leaves
//! the other core to the next).

mod convert_log;
mod corpus;
mod eval_cli;
mod experiment_cli;
mod freiburg_relations;
mod fuzz_corpus;
mod hardening_bombs;
mod hardening_limits;
mod hardening_paths;
mod kill_outputs;
mod learn_cli;
mod log_bad_input;
mod no_overwrite;
mod pinned_figures;
mod python_package;
mod reference_cli;
mod ros2_bags;
mod simulate_cli;
mod slam_cli;
