//! `echoes.json`: the sensing front-end's output, and the measurement simulator's, with
//! `echoes.csv` beside it (one row per echo, see docs/formats.md).
//!
//! ```json
//! {"speed_of_sound_mps": 343.0,
//!  "recordings": [{"recording": "rec_0000.wav", "distances_m": [3.1, 7.9], "amplitudes": [0.4, 0.1]}]}
//! ```

use crate::error::{LocalizeError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Echoes of one recording closer than this are one echo reported twice, m. One millimetre: a
/// hundredth of the default σz, and far below what the front end can separate (about
/// c/2B ≈ 9 cm for a 100–2000 Hz chirp, and its peaks are at least 0.2 m apart), so merging
/// loses nothing, while a list of thousands of copies of one distance (a faulty writer) no
/// longer costs the localizer time growing with their number.
pub const ECHO_RESOLUTION_M: f64 = 1e-3;

/// Sorts one recording's echoes by distance and merges those within [`ECHO_RESOLUTION_M`] of
/// their neighbour into one: the strongest of a run of close echoes stands for it (the first
/// on a tie). Amplitudes missing from the list count as 1.
pub fn merge_close_echoes(distances_m: &[f64], amplitudes: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut pairs: Vec<(f64, f64)> = distances_m.iter().enumerate().map(|(k, &d)| (d, amplitudes.get(k).copied().unwrap_or(1.0))).collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut d, mut a): (Vec<f64>, Vec<f64>) = (Vec::with_capacity(pairs.len()), Vec::with_capacity(pairs.len()));
    let mut last = f64::NEG_INFINITY;
    for (x, w) in pairs {
        if x - last <= ECHO_RESOLUTION_M && !d.is_empty() {
            let k = d.len() - 1;
            if w > a[k] {
                (d[k], a[k]) = (x, w);
            }
        } else {
            d.push(x);
            a.push(w);
        }
        last = x;
    }
    (d, a)
}

/// Echoes of one recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingEchoes {
    /// The recording's file name, written as `recording` (as in truth.json and result.json;
    /// `file`, the older key, is read too).
    #[serde(rename = "recording", alias = "file")]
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

/// The columns of `echoes.csv`.
pub const ECHOES_CSV_COLUMNS: [&str; 5] = ["pose", "recording", "echo", "distance_m", "amplitude"];

/// One row of `echoes.csv`.
#[derive(Serialize)]
struct EchoRow<'a> {
    pose: usize,
    recording: &'a str,
    echo: usize,
    distance_m: f64,
    amplitude: f64,
}

impl Echoes {
    /// Writes the echoes to `json_path` and, as a table, to the `.csv` beside it (atomically
    /// each; the CSV first, so a complete JSON always has its table).
    pub fn write(&self, json_path: &Path) -> Result<()> {
        let csv_path = json_path.with_extension("csv");
        let rows = self.recordings.iter().enumerate().flat_map(|(pose, r)| {
            r.distances_m.iter().zip(&r.amplitudes).enumerate().map(move |(echo, (&distance_m, &amplitude))| EchoRow {
                pose,
                recording: &r.file,
                echo,
                distance_m,
                amplitude,
            })
        });
        let bytes = crate::files::csv_bytes(&csv_path, &ECHOES_CSV_COLUMNS, rows)?;
        crate::files::write_bytes_atomic(&csv_path, &bytes)?;
        crate::files::write_json_atomic(json_path, self)
    }

    /// Reads `echoes.json` (bounded as [`crate::files::read_text`]), checks every distance
    /// and amplitude, and sorts and merges each recording's echoes
    /// ([`merge_close_echoes`]), so that the order or repetition of echoes in the file never
    /// changes a result.
    pub fn from_file(path: &Path) -> Result<Self> {
        let mut e: Echoes = crate::files::read_json(path)?;
        if !(e.speed_of_sound_mps.is_finite() && e.speed_of_sound_mps > 0.0) {
            return Err(LocalizeError::invalid(
                path,
                format!("field `speed_of_sound_mps`: must be a positive number, got {}", e.speed_of_sound_mps),
            ));
        }
        for (i, r) in e.recordings.iter_mut().enumerate() {
            if let Some(d) = r.distances_m.iter().find(|d| !(d.is_finite() && **d >= 0.0)) {
                return Err(LocalizeError::invalid(
                    path,
                    format!("field `recordings[{i}].distances_m` ({}): {d} is not a distance ≥ 0 m", r.file),
                ));
            }
            if !r.amplitudes.is_empty() && r.amplitudes.len() != r.distances_m.len() {
                return Err(LocalizeError::invalid(
                    path,
                    format!(
                        "field `recordings[{i}].amplitudes` ({}): {} amplitudes for {} distances (give one per distance, or none)",
                        r.file,
                        r.amplitudes.len(),
                        r.distances_m.len()
                    ),
                ));
            }
            if let Some(a) = r.amplitudes.iter().find(|a| !(a.is_finite() && **a >= 0.0)) {
                return Err(LocalizeError::invalid(
                    path,
                    format!("field `recordings[{i}].amplitudes` ({}): {a} is not a number ≥ 0", r.file),
                ));
            }
            (r.distances_m, r.amplitudes) = merge_close_echoes(&r.distances_m, &r.amplitudes);
        }
        Ok(e)
    }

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
    fn echoes_are_sorted_and_close_copies_merged_keeping_the_strongest() {
        let (d, a) = merge_close_echoes(&[5.0, 1.0, 5.0005, 3.0, 5.0009, 1.0], &[0.2, 0.5, 0.9, 0.1, 0.3, 0.7]);
        assert_eq!(d, vec![1.0, 3.0, 5.0005]);
        assert_eq!(a, vec![0.7, 0.1, 0.9]);
        // Echoes 2 mm apart are two echoes; missing amplitudes count as 1.
        assert_eq!(merge_close_echoes(&[2.0, 2.002], &[]), (vec![2.0, 2.002], vec![1.0, 1.0]));
        // Five thousand copies are one echo.
        assert_eq!(merge_close_echoes(&[7.5; 5000], &[]).0, vec![7.5]);
    }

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

    /// A recording is named `recording`, as in truth.json and result.json; the older `file`
    /// is still read.
    #[test]
    fn a_recording_is_named_recording_and_the_old_key_is_read() {
        let r = RecordingEchoes { file: "rec_0003.wav".into(), distances_m: vec![1.5], amplitudes: vec![1.0] };
        let text = serde_json::to_string(&r).unwrap();
        assert!(text.contains(r#""recording":"rec_0003.wav""#) && !text.contains(r#""file""#), "{text}");
        let old: RecordingEchoes = serde_json::from_str(r#"{"file": "rec_0003.wav", "distances_m": [1.5], "amplitudes": [1.0]}"#).unwrap();
        assert_eq!(old, r);
    }
}
