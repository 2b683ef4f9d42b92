//! `echoes.json`: the sensing front-end's output, and the measurement simulator's.
//!
//! ```json
//! {"speed_of_sound_mps": 343.0,
//!  "recordings": [{"file": "rec_0000.wav", "distances_m": [3.1, 7.9], "amplitudes": [0.4, 0.1]}]}
//! ```

use serde::{Deserialize, Serialize};

/// Echoes of one recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingEchoes {
    /// The recording's file name.
    pub file: String,
    /// Echo distances ξ in m, increasing.
    pub distances_m: Vec<f64>,
    /// Envelope amplitude of each echo, relative to the strongest peak of the recording.
    pub amplitudes: Vec<f64>,
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Echoes {
    /// Speed of sound used for ξ = c·κ/2.
    pub speed_of_sound_mps: f64,
    /// One entry per recording, in survey order.
    pub recordings: Vec<RecordingEchoes>,
}

impl Echoes {
    /// The distance sets ξ_1..ξ_T.
    pub fn distance_sets(&self) -> Vec<Vec<f64>> {
        self.recordings.iter().map(|r| r.distances_m.clone()).collect()
    }
}
