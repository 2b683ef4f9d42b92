//! Ground truth of a simulated dataset (`truth.json`), kept apart from what the robot knows.
//!
//! The simulator writes it; the localizer reads it only to score itself. The arrival records
//! are the same as in `arrivals.json` written by `echopipe ir`.

use crate::dataset::survey::Survey;
use crate::error::{LocalizeError, Result};
use crate::measurement_model::PipeMap;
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
    /// Two or more reflections, one of them in a pipe off the route, all on one side of the
    /// robot (robot → junction → lateral end → junction → a feature → robot): it moves with
    /// the robot at a fixed offset, unlike a static echo.
    LateralDetour,
    /// Three or more reflections.
    HigherOrder,
}

impl ArrivalKind {
    /// The name truth.json and arrivals.csv give the kind.
    pub fn name(self) -> &'static str {
        match self {
            ArrivalKind::FirstOrder => "first_order",
            ArrivalKind::LateralEnd => "lateral_end",
            ArrivalKind::SecondOrder => "second_order",
            ArrivalKind::LateralDetour => "lateral_detour",
            ArrivalKind::HigherOrder => "higher_order",
        }
    }
}

/// One physical arrival of the impulse response. A reflection at a blockage or a joint (a short
/// narrow segment) arrives from each of its two faces: one arrival per face, the near face
/// first. Paths of the same delay through the same reflectors (a static echo goes round both
/// ways) are one arrival: `multiplicity` counts them and `amplitude` is their sum, as in the
/// samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Arrival {
    /// Delay after emission in s (written to the nanosecond, a 60th of a sample at 16 kHz).
    #[serde(serialize_with = "nanoseconds")]
    pub delay_s: f64,
    /// Echo distance ξ = c·delay/2 in m (written to the micrometre).
    #[serde(serialize_with = "micrometres")]
    pub distance_m: f64,
    /// Signed amplitude relative to the direct sound, at the reference frequency (written to
    /// six significant digits).
    #[serde(serialize_with = "six_digits")]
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
    #[serde(rename = "static", default, skip_serializing_if = "is_false")]
    pub is_static: bool,
    /// How many paths arrive together here (2 for a static echo; `amplitude` is their sum).
    /// Omitted when 1.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub multiplicity: u32,
}

impl Arrival {
    /// Whether a truth with label floor `floor` lists this arrival: every first-order one,
    /// and every other at least `floor` strong (relative to the direct sound).
    pub fn is_listed(&self, floor: f64) -> bool {
        self.order == 1 || self.amplitude.abs() >= floor
    }
}

fn one() -> u32 {
    1
}

fn is_one(v: &u32) -> bool {
    *v == 1
}

fn is_false(v: &bool) -> bool {
    !*v
}

/// `v` to `decimals` decimal places: the double nearest that decimal, whose shortest
/// round-trip form is the decimal itself (the labels carry no more precision than the
/// simulation has).
fn rounded<S: serde::Serializer>(v: f64, decimals: usize, s: S) -> std::result::Result<S::Ok, S::Error> {
    let r: f64 = format!("{v:.decimals$}").parse().unwrap_or(v);
    s.serialize_f64(r)
}

fn nanoseconds<S: serde::Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    rounded(*v, 9, s)
}

fn micrometres<S: serde::Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    rounded(*v, 6, s)
}

fn six_digits<S: serde::Serializer>(v: &f64, s: S) -> std::result::Result<S::Ok, S::Error> {
    if *v == 0.0 || !v.is_finite() {
        return s.serialize_f64(*v);
    }
    let decimals = (5 - v.abs().log10().floor() as i32).clamp(0, 300) as usize;
    rounded(*v, decimals, s)
}

/// One pose of the survey.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthPose {
    /// Recording file name (as in survey.toml).
    pub recording: String,
    /// True position along the route in m.
    pub x_m: f64,
    /// Expected arrivals at that position, written as columns (`{"delay_s": [...],
    /// "amplitude": [...], ...}`, one entry per arrival in each): a pose lists hundreds, and
    /// the names of the fields would otherwise take a third of the file.
    #[serde(with = "columns")]
    pub arrivals: Vec<Arrival>,
    /// Distances of the faint echoes, m: the unlisted arrivals merged as scoring merges them
    /// (see `crate::scoring::faint_echoes`); a detection near one is real.
    #[serde(default)]
    pub faint_m: Vec<f64>,
}

/// Arrivals as columns of equal length.
mod columns {
    use super::{Arrival, ArrivalKind};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use std::sync::Arc;

    /// A value written to a number of decimals (see `super::rounded`).
    struct Fixed(f64, usize);

    impl Serialize for Fixed {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            super::rounded(self.0, self.1, s)
        }
    }

    /// A value written to six significant digits.
    struct Six(f64);

    impl Serialize for Six {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            super::six_digits(&self.0, s)
        }
    }

    /// The columns; `T` is the type of delays and distances, `A` of amplitudes (rounding
    /// wrappers when written, plain numbers when read).
    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Columns<T, A> {
        delay_s: Vec<T>,
        distance_m: Vec<T>,
        amplitude: Vec<A>,
        order: Vec<u32>,
        kind: Vec<ArrivalKind>,
        #[serde(rename = "static")]
        is_static: Vec<bool>,
        multiplicity: Vec<u32>,
        path: Vec<Vec<Arc<str>>>,
    }

    pub fn serialize<S: Serializer>(a: &[Arrival], s: S) -> Result<S::Ok, S::Error> {
        Columns {
            delay_s: a.iter().map(|x| Fixed(x.delay_s, 9)).collect(),
            distance_m: a.iter().map(|x| Fixed(x.distance_m, 6)).collect(),
            amplitude: a.iter().map(|x| Six(x.amplitude)).collect(),
            order: a.iter().map(|x| x.order).collect(),
            kind: a.iter().map(|x| x.kind).collect(),
            is_static: a.iter().map(|x| x.is_static).collect(),
            multiplicity: a.iter().map(|x| x.multiplicity).collect(),
            path: a.iter().map(|x| x.path.clone()).collect(),
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Arrival>, D::Error> {
        let c = Columns::<f64, f64>::deserialize(d)?;
        let n = c.delay_s.len();
        let lengths =
            [c.distance_m.len(), c.amplitude.len(), c.order.len(), c.kind.len(), c.is_static.len(), c.multiplicity.len(), c.path.len()];
        if lengths.iter().any(|&l| l != n) {
            return Err(serde::de::Error::custom(format!(
                "the arrival columns differ in length: delay_s has {n}, distance_m, amplitude, order, kind, static, multiplicity and path have {lengths:?}"
            )));
        }
        Ok((0..n)
            .map(|i| Arrival {
                delay_s: c.delay_s[i],
                distance_m: c.distance_m[i],
                amplitude: c.amplitude[i],
                order: c.order[i],
                kind: c.kind[i],
                path: c.path[i].clone(),
                is_static: c.is_static[i],
                multiplicity: c.multiplicity[i],
            })
            .collect())
    }
}

/// The whole `truth.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Route length in m.
    pub route_length_m: f64,
    /// The map.
    pub map: PipeMap,
    /// Positions of the route's minor reflectors (joints, bends), m: physical echoes a map may
    /// show but need not (absent from truth files that predate it: none).
    #[serde(default)]
    pub minor_reflectors_m: Vec<f64>,
    /// The poses, in recording order.
    pub poses: Vec<TruthPose>,
    /// Seed of the run that made the dataset.
    #[serde(default)]
    pub seed: u64,
    /// Arrivals other than first-order ones weaker than this (relative to the direct sound)
    /// are not listed (the survey's `label_floor`; 0 when every arrival is).
    #[serde(default)]
    pub label_floor: f64,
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
