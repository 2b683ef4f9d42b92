//! # echopipe-sim
//!
//! Simulates how sound travels through buried pipe networks, for a robot with a co-located
//! loudspeaker and microphone (Worley et al., "Acoustic Echo Sensing for Robot Localization in
//! Buried Pipe Networks").
//!
//! * [`network`]: layouts (TOML) → a validated petgraph network, routes and route maps.
//! * [`acoustics`]: scattering models of every feature kind, wall losses, path enumeration
//!   and band-limited rendering of impulse responses, the exact frequency-domain network
//!   solver, and the (1,1) mode of an off-axis sensor.
//! * [`robot`]: surveys: trajectories with noisy odometry, chirps, noise, recordings, datasets.
//! * [`scenario`]: a layout file as a whole: the network, the synthesizer's and the survey's
//!   settings.
//!
//! Dependencies beyond the ones asked for: `faer` for the exact solver's sparse LU (pure Rust,
//! a symbolic factorisation that is computed once and reused for every frequency bin, complex
//! arithmetic on the same `num-complex` type as rustfft), with its default features off so
//! that it pulls no second `rand`; `realfft` for real-input FFTs on top of rustfft;
//! `thiserror` for the error types.
//!
//! ```
//! use sim::scenario::Scenario;
//! use sim::acoustics::synthesizer::Synthesizer;
//! let layout = r#"
//!     [[nodes]]
//!     id = "A"
//!     kind = "closed_end"
//!     [[nodes]]
//!     id = "B"
//!     kind = "closed_end"
//!     [[pipes]]
//!     id = "p"
//!     from = "A"
//!     to = "B"
//!     length_m = 10.0
//! "#;
//! let sc = Scenario::from_toml(layout, "<doc>", std::path::Path::new(".")).unwrap();
//! let route = sc.network.default_route().unwrap();
//! let synth = Synthesizer::new(&sc.network, route, sc.synthesis.clone());
//! let ir = synth.impulse_response(4.0).unwrap();
//! // The nearest echo is from A, 4 m away.
//! assert!((ir.arrivals[0].distance_m - 4.0).abs() < 1e-9);
//! ```
//!
//! Determinism: every function here is deterministic; randomness lives in `robot` and takes
//! an explicit seed.

pub mod acoustics;
pub mod error;
pub mod limits;
pub mod network;
pub mod robot;
pub mod scenario;

pub use error::{ConfigError, Result, SimError};
