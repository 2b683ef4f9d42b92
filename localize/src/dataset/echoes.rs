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

    /// The distance sets keeping only echoes whose amplitude is at least `min_amplitude` (an
    /// echo without an amplitude is kept).
    pub fn distance_sets_above(&self, min_amplitude: f64) -> Vec<Vec<f64>> {
        self.recordings
            .iter()
            .map(|r| {
                r.distances_m
                    .iter()
                    .enumerate()
                    .filter(|&(k, _)| r.amplitudes.get(k).is_none_or(|&a| a >= min_amplitude))
                    .map(|(_, &d)| d)
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weak_echoes_are_dropped_and_echoes_without_amplitude_kept() {
        let e = Echoes {
            speed_of_sound_mps: 343.0,
            recordings: vec![
                RecordingEchoes { file: "a".into(), distances_m: vec![1.0, 2.0, 3.0], amplitudes: vec![1.0, 0.1, 0.3] },
                RecordingEchoes { file: "b".into(), distances_m: vec![4.0, 5.0], amplitudes: vec![0.2] },
            ],
        };
        assert_eq!(e.distance_sets_above(0.25), vec![vec![1.0, 3.0], vec![5.0]]);
        assert_eq!(e.distance_sets_above(0.0), e.distance_sets());
    }
}
