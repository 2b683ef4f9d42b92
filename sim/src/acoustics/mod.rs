//! Plane-wave acoustics of pipe networks: scattering models, losses, paths and rendering.

pub mod attenuation;
pub mod exact_solver;
pub mod graph;
pub mod impulse_response;
pub mod paths;
pub mod scattering;
pub mod sensor_mode;
pub mod settings;
pub mod synthesizer;
