//! Limits on the work a layout or survey may ask for, checked before the work starts.
//!
//! Every size a setting implies (recordings per survey, samples per recording, samples held
//! in memory, paths per impulse response, joints per pipe, false echoes per pose) is computed
//! from the settings and compared with a limit here, so that a typing error (`step_m =
//! 0.001`, `recording_s = 1e6`, a pipe of 1e300 m) is refused with a message instead of
//! running for hours or exhausting memory. The defaults are far above any survey of the
//! paper or of the benchmark (a 7.5 km survey at 2 m steps is 3 750 recordings of 24 000
//! samples); a layout raises them in a `[limits]` table, and `echopipe simulate` takes
//! `--max-recordings`.
//!
//! ```toml
//! [limits]
//! max_recordings = 50000
//! ```

use crate::error::{ConfigError, Result};
use serde::{Deserialize, Serialize};

/// The limits (defaults in [`Limits::default`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Most recordings (poses) of one survey (default 20 000: 40 km at 2 m steps).
    pub max_recordings: u64,
    /// Most samples of one recording (default 2²², 262 s at 16 kHz).
    pub max_samples_per_recording: u64,
    /// Most recording samples of one survey, all held in memory as 32-bit floats until the
    /// shared recorder gain is known (default 2²⁸: 1 GiB).
    pub max_survey_samples: u64,
    /// Most path branches the path search may explore for one impulse response (default
    /// 2 000 000; the shipped layouts need at most a few tens of thousands).
    pub max_paths: u64,
    /// Most joints one pipe may hold (`joint_spacing_m`; default 10 000).
    pub max_joints_per_pipe: u64,
    /// Longest pipe, m (default 100 km).
    pub max_pipe_length_m: f64,
    /// Most false echoes per pose of the measurement model (θfp; default 1 000).
    pub max_false_echoes: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_recordings: 20_000,
            max_samples_per_recording: 1 << 22,
            max_survey_samples: 1 << 28,
            max_paths: 2_000_000,
            max_joints_per_pipe: 10_000,
            max_pipe_length_m: 100_000.0,
            max_false_echoes: 1_000,
        }
    }
}

impl Limits {
    /// Checks the values of a `[limits]` table read from `file`.
    pub fn check(&self, file: &str) -> Result<()> {
        let e = |f: &str, m: String| ConfigError::new(file, "limits", f, m).into();
        for (f, v) in [
            ("max_recordings", self.max_recordings),
            ("max_samples_per_recording", self.max_samples_per_recording),
            ("max_survey_samples", self.max_survey_samples),
            ("max_paths", self.max_paths),
            ("max_joints_per_pipe", self.max_joints_per_pipe),
        ] {
            if v == 0 {
                return Err(e(f, "must be at least 1".into()));
            }
        }
        if !(self.max_pipe_length_m.is_finite() && self.max_pipe_length_m > 0.0) {
            return Err(e("max_pipe_length_m", format!("must be a positive number of m, got {}", self.max_pipe_length_m)));
        }
        Ok(())
    }
}

/// A number for a message: plain when it reads well, else in exponent form (`-1e308`).
pub fn num(v: f64) -> String {
    if v != 0.0 && !(1e-6..1e9).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") }
}

/// The error of a size beyond its limit: names the setting, the size it implies, the limit and
/// how to raise it.
pub fn exceeded(file: &str, table: &str, field: &str, implied: String, limit: impl std::fmt::Display, how: &str) -> ConfigError {
    ConfigError::new(file, table, field, format!("{implied}, more than the limit of {limit}; {how}"))
}
