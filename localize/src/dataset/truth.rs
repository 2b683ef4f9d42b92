//! Ground truth of a simulated dataset (`truth.json`), kept apart from what the robot knows.
//!
//! The simulator writes it; the localizer reads it only to score itself. The arrival records
//! are the same as in `arrivals.json` written by `echopipe ir`.

use crate::dataset::survey::Survey;
use crate::error::{LocalizeError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What kind of path an arrival took.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArrivalKind {
    /// One reflection at a feature on the route (paper: direct echo, |m − x|).
    FirstOrder,
    /// One reflection reached through a pipe off the route (a lateral's far end, |m − x| + l).
    LateralEnd,
    /// Two reflections (paper: static echo when they lie on either side of the robot).
    SecondOrder,
    /// Three or more reflections.
    HigherOrder,
}

/// One arrival of the impulse response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Arrival {
    /// Delay after emission in s.
    pub delay_s: f64,
    /// Echo distance ξ = c·delay/2 in m.
    pub distance_m: f64,
    /// Signed amplitude relative to the direct sound, at the reference frequency.
    pub amplitude: f64,
    /// Number of reflections.
    pub order: u32,
    /// Path class.
    pub kind: ArrivalKind,
    /// Ids of the scatterers where the wave reflected or met a network node, in order.
    /// (Shared strings: a survey labels hundreds of thousands of arrivals with a few ids.)
    pub path: Vec<std::sync::Arc<str>>,
    /// True for a second-order echo whose two reflections lie on opposite sides of the robot:
    /// the paper's static echo, whose distance does not change while the robot moves.
    #[serde(rename = "static", default)]
    pub is_static: bool,
}

/// The map of the route (paper eq. 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthMap {
    /// M_c: positions along the route in m.
    pub positions_m: Vec<f64>,
    /// M_l: lateral lengths in m (0 for manholes).
    pub lateral_lengths_m: Vec<f64>,
}

/// One pose of the survey.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthPose {
    /// Recording file name (as in survey.toml).
    pub recording: String,
    /// True position along the route in m.
    pub x_m: f64,
    /// Expected arrivals at that position.
    pub arrivals: Vec<Arrival>,
}

/// The whole `truth.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Route length in m.
    pub route_length_m: f64,
    /// The map.
    pub map: TruthMap,
    /// The poses, in recording order.
    pub poses: Vec<TruthPose>,
    /// Seed of the run that made the dataset.
    #[serde(default)]
    pub seed: u64,
}

impl Truth {
    /// Reads `truth.json` and checks that it is the truth of `survey`: one pose per recording,
    /// named as the recordings in the same order, at finite positions. A truth of another
    /// survey (a folder mixed by an interrupted run) is an error, not a shorter score.
    pub fn from_file_for(path: &Path, survey: &Survey) -> Result<Self> {
        let t: Truth = crate::files::read_json(path)?;
        if t.poses.len() != survey.recordings.len() {
            return Err(LocalizeError::invalid(
                path,
                format!(
                    "field `poses`: {} poses, but survey.toml lists {} recordings — the truth belongs to another survey",
                    t.poses.len(),
                    survey.recordings.len()
                ),
            ));
        }
        if let Some((i, (p, r))) = t.poses.iter().zip(&survey.recordings).enumerate().find(|(_, (p, r))| p.recording != r.file) {
            return Err(LocalizeError::invalid(
                path,
                format!(
                    "field `poses[{i}].recording`: `{}`, but survey.toml lists `{}` there — the truth belongs to another survey",
                    p.recording, r.file
                ),
            ));
        }
        if let Some((i, p)) = t.poses.iter().enumerate().find(|(_, p)| !p.x_m.is_finite()) {
            return Err(LocalizeError::invalid(path, format!("field `poses[{i}].x_m`: must be a finite number, got {}", p.x_m)));
        }
        if t.map.positions_m.len() != t.map.lateral_lengths_m.len() {
            return Err(LocalizeError::invalid(path, "field `map`: positions_m and lateral_lengths_m must have one entry per feature"));
        }
        Ok(t)
    }
}
