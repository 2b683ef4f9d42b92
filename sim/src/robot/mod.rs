//! The virtual robot: survey settings, chirp, noise, trajectory, recordings, datasets, and
//! the measurement-level simulator.

pub mod chirp;
pub mod dataset;
pub mod measurements;
pub mod noise;
pub mod recording;
pub mod settings;
pub mod trajectory;
