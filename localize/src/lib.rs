//! # echopipe-localize
//!
//! The robot side of EchoPipe: it works on real recordings as well as simulated ones, and
//! never depends on the simulator.

pub mod dataset;
pub mod error;
pub mod files;
pub mod measurement_model;

pub use error::{LocalizeError, Result};
