//! # echopipe-localize
//!
//! The robot side of EchoPipe: it works on real recordings as well as simulated ones, and
//! never depends on the simulator.
//!
//! * [`dataset`]: the formats a robot produces (survey.toml, echoes.json) and the simulator's
//!   truth.json.
//! * [`dsp`] and [`sensing`]: deconvolution, band-pass, envelope, peaks → echo distances.
//! * [`scoring`]: precision and recall of detections against truth.
//! * [`measurement_model`]: the paper's p(z | x), used by tests and the measurement simulator.
//!
//! Determinism: nothing here draws random numbers; parallel loops collect in input order, so
//! results do not depend on the thread count.

pub mod dataset;
pub mod dsp;
pub mod error;
pub mod files;
pub mod limits;
pub mod measurement_model;
pub mod numeric;
pub mod pose_graph;
pub mod scoring;
pub mod sections;
pub mod sensing;
pub mod slam;

pub use error::{LocalizeError, Result};
