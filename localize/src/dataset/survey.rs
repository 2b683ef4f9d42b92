//! `survey.toml`: what a robot knows about a survey — the format for real recordings too.
//!
//! ```toml
//! sample_rate_hz = 16000
//! speed_of_sound_mps = 343.0
//! chirp_file = "chirp.wav"
//! sigma_u_m = 0.1          # odometry noise per step, m
//! sigma_z_m = 0.1          # echo-distance uncertainty, m (at least 0.001)
//! start_position_m = 0.5   # known position of the first recording along the pipe
//! end_position_m = 27.1    # known position of the last recording (optional)
//! route_length_m = 27.6    # distance between the pipe's ends (manholes), m
//! sensing_range_m = 80.0   # farthest echo the sensing reports (optional; else from the echoes)
//! seed = 7                 # simulated datasets only
//! measurement_level = true # only when simulated without acoustics: echoes.json, no WAVs
//!
//! [chirp]                  # how the chirp was made (informative)
//! kind = "linear"
//! start_hz = 100.0
//! end_hz = 2000.0
//! duration_s = 1.0
//!
//! [[recordings]]
//! file = "rec_0000.wav"
//! odometry_m = 0.0         # distance driven since the previous recording (0 for the first)
//! ```
//! Paths are relative to the folder of survey.toml. Only what the robot can know is here; a
//! simulator's ground truth goes to `truth.json`.

use crate::error::{LocalizeError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How the chirp was generated (informative; the chirp file is what deconvolution uses).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChirpInfo {
    /// `linear` or `exponential`.
    pub kind: String,
    /// Start frequency in Hz.
    pub start_hz: f64,
    /// End frequency in Hz.
    pub end_hz: f64,
    /// Duration in s.
    pub duration_s: f64,
}

/// One recording.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingEntry {
    /// WAV file name, relative to survey.toml, written as `recording` (the key truth.json,
    /// echoes.json and result.json use; `file`, the older key, is read too).
    #[serde(rename = "recording", alias = "file")]
    pub file: String,
    /// Odometry since the previous recording in m (0 for the first).
    pub odometry_m: f64,
}

/// The survey manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Survey {
    /// Sample rate of every WAV in Hz.
    pub sample_rate_hz: u32,
    /// Speed of sound in m/s.
    pub speed_of_sound_mps: f64,
    /// The emitted chirp, a WAV file.
    pub chirp_file: String,
    /// Odometry standard deviation per step in m.
    pub sigma_u_m: f64,
    /// Echo-distance standard deviation in m.
    pub sigma_z_m: f64,
    /// Known position of the first recording in m.
    pub start_position_m: f64,
    /// Known position of the last recording in m, if known.
    pub end_position_m: Option<f64>,
    /// Length of the pipe between its known ends, in m.
    pub route_length_m: f64,
    /// Farthest echo distance the sensing can report, m, when the dataset knows it (the
    /// measurement simulator's range); otherwise the localizer takes it from the echoes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensing_range_m: Option<f64>,
    /// Internal diameter of the pipe the robot drives, m, when known: the front end then
    /// removes the wall's viscothermal dispersion from every echo distance
    /// (`dsp::dispersion`). A simulated survey gives the route's (the length-weighted
    /// harmonic mean where its pipes differ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pipe_diameter_m: Option<f64>,
    /// Seed of a simulated dataset.
    #[serde(default)]
    pub seed: Option<u64>,
    /// How the chirp was made.
    pub chirp: Option<ChirpInfo>,
    /// True for a dataset simulated at the measurement level (`simulate --measurements-only`):
    /// its entries are poses whose echoes are in echoes.json, with no chirp and no WAV files.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub measurement_level: bool,
    /// The recordings in order (the poses, for a measurement-level dataset).
    pub recordings: Vec<RecordingEntry>,
}

impl Survey {
    /// Reads and checks `survey.toml`.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = crate::files::read_text(path)?;
        let s: Survey = toml::from_str(&text).map_err(|e| LocalizeError::invalid(path, e.to_string()))?;
        s.check().map_err(|m| LocalizeError::invalid(path, m))?;
        Ok(s)
    }

    /// Checks the values; the message names the field.
    pub fn check(&self) -> std::result::Result<(), String> {
        let pos = |v: f64, f: &str| {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err(format!("field `{f}`: must be a positive number, got {v}")) }
        };
        let nonneg = |v: f64, f: &str| {
            if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(format!("field `{f}`: must be a number ≥ 0, got {v}")) }
        };
        if self.sample_rate_hz == 0 {
            return Err("field `sample_rate_hz`: must be positive".into());
        }
        pos(self.speed_of_sound_mps, "speed_of_sound_mps")?;
        nonneg(self.sigma_u_m, "sigma_u_m")?;
        pos(self.sigma_z_m, "sigma_z_m")?;
        let resolution = crate::dataset::echoes::ECHO_RESOLUTION_M;
        if self.sigma_z_m < resolution {
            return Err(format!("field `sigma_z_m`: must be at least the echo resolution, {resolution} m, got {}", self.sigma_z_m));
        }
        pos(self.route_length_m, "route_length_m")?;
        if let Some(r) = self.sensing_range_m {
            pos(r, "sensing_range_m")?;
        }
        if let Some(d) = self.pipe_diameter_m {
            pos(d, "pipe_diameter_m")?;
        }
        nonneg(self.start_position_m, "start_position_m")?;
        if let Some(e) = self.end_position_m {
            nonneg(e, "end_position_m")?;
        }
        if self.recordings.is_empty() {
            return Err("field `recordings`: the survey lists no recordings".into());
        }
        let max_span = crate::limits::MAX_SPAN_M;
        for (f, v) in [("route_length_m", self.route_length_m), ("sigma_u_m", self.sigma_u_m), ("sigma_z_m", self.sigma_z_m)] {
            if v > max_span {
                return Err(format!("field `{f}`: {v:.3e} m is more than the {max_span} m a survey may span; are the units metres?"));
            }
        }
        if self.recordings.len() > crate::limits::MAX_POSES {
            return Err(format!(
                "field `recordings`: {} recordings, more than the {} one survey may hold",
                self.recordings.len(),
                crate::limits::MAX_POSES
            ));
        }
        for (i, r) in self.recordings.iter().enumerate() {
            // A step longer than the whole route cannot be driven between two recordings.
            if !(r.odometry_m.is_finite() && r.odometry_m.abs() <= self.route_length_m) {
                return Err(format!(
                    "field `recordings[{i}].odometry_m`: must be a number of m no longer than the route ({} m), got {}",
                    self.route_length_m, r.odometry_m
                ));
            }
        }
        Ok(())
    }

    /// Odometry u_1..u_T (the first recording's entry is skipped).
    pub fn odometry(&self) -> Vec<f64> {
        self.recordings.iter().skip(1).map(|r| r.odometry_m).collect()
    }

    /// The TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let s = Survey {
            sample_rate_hz: 16000,
            speed_of_sound_mps: 343.0,
            chirp_file: "chirp.wav".into(),
            sigma_u_m: 0.1,
            sigma_z_m: 0.1,
            start_position_m: 0.5,
            end_position_m: Some(27.1),
            route_length_m: 27.6,
            sensing_range_m: None,
            pipe_diameter_m: Some(0.15),
            seed: Some(3),
            chirp: Some(ChirpInfo { kind: "linear".into(), start_hz: 100.0, end_hz: 2000.0, duration_s: 1.0 }),
            measurement_level: false,
            recordings: vec![
                RecordingEntry { file: "rec_0000.wav".into(), odometry_m: 0.0 },
                RecordingEntry { file: "rec_0001.wav".into(), odometry_m: 2.03 },
            ],
        };
        let back: Survey = toml::from_str(&s.to_toml()).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.odometry(), vec![2.03]);
        let bad = Survey { pipe_diameter_m: Some(-0.1), ..s };
        assert!(bad.check().unwrap_err().contains("`pipe_diameter_m`"));
    }
}
