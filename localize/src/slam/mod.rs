//! Localization along a pipe from echoes and odometry.
//!
//! * **echo-slam** (the default, [`echo_slam`]): joint estimation of the poses and of the
//!   reflectors the echoes come from, with a generative model of the echo sets and calibrated
//!   uncertainty. Built for echoes detected in real recordings.
//! * **advanced** (the paper's Advanced algorithm, the journal's PGO2nd; [`advanced`]):
//!   sections → static-echo classification → (x, l) hypotheses → relative poses by
//!   correlation → robust pose-graph optimisation → the (x, l) map.
//! * **simple** (PGO1st; [`simple`]): relative poses from the 1-D correlation of mirrored
//!   echo sets, the same robust optimisation.
//! * Baselines ([`baselines`]): odometry only; odometry with the end priors; idealised loop
//!   closures emulating perfect short-range vision (they need the truth).
//!
//! Priors: the start position x₀ is always known (the robot enters at a manhole); the far end
//! is optional ([`Priors`]): the preprint assumes both ends known, the journal only x₀.
//!
//! Settings are checked once ([`Settings::check`]) into a [`CheckedSettings`] that a
//! [`Localizer`] is made from; every algorithm reads its own part of it, with one value per
//! setting whatever produced the echoes (WAVs or the measurement model).

pub mod advanced;
pub mod baselines;
pub mod classification;
pub mod echo_slam;
pub mod features;
pub mod map;
pub mod metrics;
pub mod relation_graph;
pub mod relations;
pub mod simple;

use crate::dataset::echoes::{ECHO_RESOLUTION_M, Echoes};
use crate::dataset::survey::Survey;
use crate::limits::{MAX_POSES, MAX_SPAN_M};
use crate::pose_graph::gnc::GncSettings;
use crate::pose_graph::{Edge, PoseGraph, Prior};
use crate::sections::SectionSettings;
use crate::{LocalizeError, Result};
use classification::ClassSettings;
use map::{MappedFeature, ProbabilityMap};
use relations::RelationSettings;
use std::fmt;
use std::ops::Range;

/// What the localizer is given.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// Echo distances ξ_t per pose, m.
    pub echoes: Vec<Vec<f64>>,
    /// The amplitude of each echo relative to the strongest of its recording (the same shape
    /// as `echoes`; 1 for measurement-level echoes, which carry none).
    pub amplitudes: Vec<Vec<f64>>,
    /// Odometry u_1..u_{T}: one fewer than poses, m.
    pub odometry: Vec<f64>,
    /// Echo-distance standard deviation σz, m.
    pub sigma_z_m: f64,
    /// Odometry standard deviation per step σu, m.
    pub sigma_u_m: f64,
    /// Known position of the first pose, m.
    pub start_m: f64,
    /// Known position of the last pose, if known, m.
    pub end_m: Option<f64>,
    /// Sensing range (largest echo distance considered), m.
    pub range_m: f64,
    /// Where the reflector the robot entered at lies (the route's start node, a manhole or a
    /// pipe end), when known, m. Route positions count from it, so it is 0 for every survey
    /// whose start position is given along its route.
    pub start_reflector_m: Option<f64>,
}

/// What is known of the robot's position besides odometry and echoes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Priors {
    /// Only the start x₀ (the journal version): the robot enters at a known manhole.
    Start,
    /// The start and the last pose (the preprint): both ends are manholes seen from above.
    StartAndEnd,
}

impl Priors {
    /// Both kinds, in the order results are reported.
    pub const ALL: [Priors; 2] = [Priors::Start, Priors::StartAndEnd];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Priors::Start => "x0",
            Priors::StartAndEnd => "ends",
        }
    }
}

/// Most echoes of one pose the localizer uses: the strongest (the nearest on a tie). The
/// richest echo sets of the benchmark (long_pipe from WAVs) hold about 95; the cap bounds the
/// cost of association and correlation per pose pair whatever the input (a warning says when
/// it bites).
pub const MAX_ECHOES_PER_POSE: usize = 256;

/// Echo sets farther than this beyond the farthest echo heard are out of range, m: the
/// sensing range of a dataset is its farthest echo plus this margin.
pub const RANGE_FROM_ECHOES_MARGIN_M: f64 = 1.0;

impl Input {
    /// An input whose echoes carry no amplitudes (all 1), as the measurement model's, on a
    /// route that starts at a reflector at 0.
    #[allow(clippy::too_many_arguments)]
    pub fn without_amplitudes(
        echoes: Vec<Vec<f64>>,
        odometry: Vec<f64>,
        sigma_z_m: f64,
        sigma_u_m: f64,
        start_m: f64,
        end_m: Option<f64>,
        range_m: f64,
    ) -> Self {
        let amplitudes = echoes.iter().map(|z| vec![1.0; z.len()]).collect();
        Input { echoes, amplitudes, odometry, sigma_z_m, sigma_u_m, start_m, end_m, range_m, start_reflector_m: Some(0.0) }
    }

    /// The localizer's input from a survey manifest and its echoes. The sensing range comes
    /// from the data: the survey's `sensing_range_m` when it records one, else the farthest
    /// echo plus [`RANGE_FROM_ECHOES_MARGIN_M`] — never the route's length.
    pub fn from_dataset(survey: &Survey, echoes: &Echoes, priors: Priors) -> Result<Self> {
        if echoes.recordings.len() != survey.recordings.len() {
            return Err(LocalizeError::Input(format!(
                "the echoes list {} recordings but survey.toml lists {}",
                echoes.recordings.len(),
                survey.recordings.len()
            )));
        }
        let farthest = echoes.recordings.iter().flat_map(|r| r.distances_m.iter().copied()).fold(0.0, f64::max);
        let range_m = survey.sensing_range_m.unwrap_or(farthest + RANGE_FROM_ECHOES_MARGIN_M);
        Ok(Input {
            echoes: echoes.distance_sets(),
            amplitudes: echoes
                .recordings
                .iter()
                .map(|r| (0..r.distances_m.len()).map(|k| r.amplitudes.get(k).copied().unwrap_or(1.0)).collect())
                .collect(),
            odometry: survey.odometry(),
            sigma_z_m: survey.sigma_z_m,
            sigma_u_m: survey.sigma_u_m,
            start_m: survey.start_position_m,
            end_m: if priors == Priors::StartAndEnd { survey.end_position_m } else { None },
            range_m,
            start_reflector_m: Some(0.0),
        })
    }

    /// Checks lengths and values; the message names the field.
    pub fn check(&self) -> Result<()> {
        let bad = |m: String| Err(LocalizeError::Input(m));
        if self.echoes.is_empty() {
            return bad("no poses: the echo list is empty".into());
        }
        if self.echoes.len() > MAX_POSES {
            return bad(format!("{} poses, more than the {MAX_POSES} one run may localize; split the survey", self.echoes.len()));
        }
        if self.odometry.len() + 1 != self.echoes.len() {
            return bad(format!(
                "odometry has {} steps but there are {} poses (expected {})",
                self.odometry.len(),
                self.echoes.len(),
                self.echoes.len() - 1
            ));
        }
        if self.amplitudes.len() != self.echoes.len() || self.amplitudes.iter().zip(&self.echoes).any(|(a, z)| a.len() != z.len()) {
            return bad("amplitudes must give one value per echo of every pose".into());
        }
        if let Some(t) = self.odometry.iter().position(|u| !u.is_finite()) {
            return bad(format!("odometry step {} is not a finite number", t + 1));
        }
        for (t, z) in self.echoes.iter().enumerate() {
            if let Some(v) = z.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return bad(format!("pose {t}: echo distance {v} is not a number ≥ 0"));
            }
        }
        if let Some((t, v)) =
            self.amplitudes.iter().enumerate().find_map(|(t, a)| a.iter().find(|v| !(v.is_finite() && **v >= 0.0)).map(|v| (t, *v)))
        {
            return bad(format!("pose {t}: echo amplitude {v} is not a number ≥ 0"));
        }
        for (name, v) in [("sigma_z_m", self.sigma_z_m), ("range_m", self.range_m)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be a positive number, got {v}"));
            }
        }
        if self.sigma_z_m < ECHO_RESOLUTION_M {
            // Echoes closer than the resolution are merged; a finer σz would also make every
            // correlation grid finer than any detector resolves.
            return bad(format!("sigma_z_m must be at least the echo resolution, {ECHO_RESOLUTION_M} m, got {}", self.sigma_z_m));
        }
        if !(self.sigma_u_m.is_finite() && self.sigma_u_m >= 0.0) {
            return bad(format!("sigma_u_m must be a number ≥ 0, got {}", self.sigma_u_m));
        }
        if !self.start_m.is_finite() || self.end_m.is_some_and(|e| !e.is_finite()) {
            return bad("the start and end positions must be finite numbers".into());
        }
        let driven: f64 = self.odometry.iter().map(|u| u.abs()).sum();
        for (name, v) in [
            ("the odometry (the sum of its steps)", driven),
            ("sigma_u_m", self.sigma_u_m),
            ("range_m", self.range_m),
            ("sigma_z_m", self.sigma_z_m),
            ("start_m", self.start_m.abs()),
            ("end_m", self.end_m.unwrap_or(0.0).abs()),
        ] {
            if v > MAX_SPAN_M {
                return bad(format!("{name} spans {v:.3e} m, more than the {MAX_SPAN_M} m a survey may span; are the units metres?"));
            }
        }
        Ok(())
    }

    /// The input the algorithms see: each pose's echoes sorted, copies closer than
    /// [`ECHO_RESOLUTION_M`](crate::dataset::echoes::ECHO_RESOLUTION_M) merged, and at most
    /// [`MAX_ECHOES_PER_POSE`] kept. Also returns how many poses lost echoes to the cap.
    pub fn bounded(&self) -> (Input, usize) {
        let mut capped = 0;
        let (echoes, amplitudes) = self
            .echoes
            .iter()
            .zip(&self.amplitudes)
            .map(|(z, a)| {
                let (mut z, mut a) = crate::dataset::echoes::merge_close_echoes(z, a);
                if z.len() > MAX_ECHOES_PER_POSE {
                    capped += 1;
                    let mut order: Vec<usize> = (0..z.len()).collect();
                    order.sort_by(|&i, &j| a[j].total_cmp(&a[i]).then(z[i].total_cmp(&z[j])));
                    order.truncate(MAX_ECHOES_PER_POSE);
                    order.sort_unstable();
                    (z, a) = (order.iter().map(|&k| z[k]).collect(), order.iter().map(|&k| a[k]).collect());
                }
                (z, a)
            })
            .unzip();
        (Input { echoes, amplitudes, ..self.clone() }, capped)
    }

    /// Dead reckoning from the start.
    pub fn dead_reckoning(&self) -> Vec<f64> {
        let mut x = vec![self.start_m];
        for u in &self.odometry {
            x.push(x[x.len() - 1] + u);
        }
        x
    }

    /// σu, floored at 1 mm so that a noise-free odometry still gives a solvable graph.
    pub fn sigma_u(&self) -> f64 {
        self.sigma_u_m.max(1e-3)
    }

    /// The echo sets keeping only echoes at least `min_amplitude` strong.
    pub fn echoes_above(&self, min_amplitude: f64) -> Vec<Vec<f64>> {
        self.echoes
            .iter()
            .zip(&self.amplitudes)
            .map(|(z, a)| z.iter().zip(a).filter(|(_, a)| **a >= min_amplitude).map(|(d, _)| *d).collect())
            .collect()
    }

    /// The pose graph every algorithm starts from: the odometry edges and the priors (x₀, and
    /// the last pose when its position is known); variables 0..n are the poses.
    pub fn base_graph(&self) -> PoseGraph {
        let n = self.echoes.len();
        let mut g = PoseGraph { n, ..Default::default() };
        for (t, &u) in self.odometry.iter().enumerate() {
            g.fixed.push(Edge { i: t, j: t + 1, value: u, sigma: self.sigma_u() });
        }
        g.priors.push(Prior { t: 0, value: self.start_m, sigma: PRIOR_SIGMA_M });
        if let Some(e) = self.end_m {
            g.priors.push(Prior { t: n - 1, value: e, sigma: PRIOR_SIGMA_M });
        }
        g
    }
}

/// Standard deviation of a known position, m.
pub const PRIOR_SIGMA_M: f64 = 1e-6;

/// The algorithms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Algorithm {
    /// Joint pose-and-reflector echo SLAM (the default).
    EchoSlam,
    /// The paper's Advanced algorithm (PGO2nd).
    Advanced,
    /// The paper's Simple algorithm (PGO1st).
    Simple,
    /// Odometry only.
    Odometry,
    /// Odometry with the start and end priors.
    OdometryEnds,
    /// Perfect loop closures near features, odometry and end priors.
    LoopClosure,
}

impl Algorithm {
    /// Every algorithm, in the order results are reported.
    pub const ALL: [Algorithm; 6] =
        [Algorithm::EchoSlam, Algorithm::Advanced, Algorithm::Simple, Algorithm::Odometry, Algorithm::OdometryEnds, Algorithm::LoopClosure];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::EchoSlam => "echo-slam",
            Algorithm::Advanced => "advanced",
            Algorithm::Simple => "simple",
            Algorithm::Odometry => "odometry",
            Algorithm::OdometryEnds => "odometry-ends",
            Algorithm::LoopClosure => "loop-closure",
        }
    }

    /// Parses a name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == s)
    }
}

/// Why an estimate may not be what it seems. Each says where.
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// One pose only: its position is the known start.
    SinglePose,
    /// The far end is not known, so odometry-ends is plain odometry.
    FarEndUnknown,
    /// A robust pass of the paper's algorithms found the graph singular and kept the previous
    /// estimate.
    SingularPass {
        /// The pass, from 1.
        pass: usize,
    },
    /// No echo constraint passed the tests: the estimate is odometry with the known ends.
    NoEchoConstraint,
    /// Between two poses the estimate departs from odometry by more than the consistency test
    /// allows: the echoes moved the robot by `sigmas` odometry standard deviations.
    OdometryDisagrees {
        /// The step's later pose.
        pose: usize,
        /// How far, in σu.
        sigmas: f64,
    },
    /// Poses whose position the echoes leave ambiguous: other associations, together likely
    /// enough, put them more than the error threshold away, up to `spread_m` (their σ
    /// includes it).
    Ambiguous {
        /// The poses.
        poses: Range<usize>,
        /// Largest distance to the other association's estimate, m.
        spread_m: f64,
    },
    /// Poses heard more echoes than the localizer uses ([`MAX_ECHOES_PER_POSE`]): only the
    /// strongest were kept.
    EchoesCapped {
        /// How many poses.
        poses: usize,
    },
    /// So many reflectors were confirmed within range of one another (clutter, or a robot
    /// standing still) that the joint solve would cost more than its bound: the `tracks` with
    /// fewest echoes were left out of the map and their echoes unexplained.
    MapThinned {
        /// How many tracks.
        tracks: usize,
    },
    /// The estimate expects more of its poses to lie beyond the error threshold (0.5 m) than
    /// the share at which a survey counts as failed
    /// ([`metrics::FAILED_SURVEY_ERROR_RATE`]): by its own account it is unreliable.
    Unreliable {
        /// The mean over the poses of each one's probability to lie beyond the threshold.
        expected_error_rate: f64,
    },
    /// Poses whose echoes the model explains poorly: strong echoes left unexplained, or
    /// residuals far beyond their σ.
    Unexplained {
        /// The poses.
        poses: Range<usize>,
        /// Share of their strong echoes left unexplained.
        unexplained_share: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::SinglePose => write!(f, "a single pose: its position is the known start"),
            Warning::MapThinned { tracks } => write!(
                f,
                "{tracks} reflectors with the fewest echoes were left out of the joint solve to bound its cost (dense clutter, or a robot standing still)"
            ),
            Warning::FarEndUnknown => write!(f, "the far end is not known: odometry-ends equals odometry"),
            Warning::SingularPass { pass } => write!(f, "pass {pass}: the pose graph is singular; keeping the previous estimate"),
            Warning::NoEchoConstraint => write!(f, "no echo constraint passed the tests: falling back to odometry with the known ends"),
            Warning::OdometryDisagrees { pose, sigmas } => {
                write!(f, "pose {pose}: the echoes move the robot {sigmas:.1} odometry standard deviations from its odometry step")
            }
            Warning::Ambiguous { poses, spread_m } => write!(
                f,
                "poses {}–{}: the echoes leave another placement up to {spread_m:.2} m away likely enough to matter (included in σ)",
                poses.start,
                poses.end.saturating_sub(1)
            ),
            Warning::EchoesCapped { poses } => {
                write!(
                    f,
                    "{poses} pose(s) have more than {MAX_ECHOES_PER_POSE} echoes; only the strongest {MAX_ECHOES_PER_POSE} of each were used"
                )
            }
            Warning::Unreliable { expected_error_rate } => write!(
                f,
                "the estimate expects {:.0} % of its poses to lie more than {} m off (a survey with more than {:.0} % off counts as failed): treat it as unreliable",
                100.0 * expected_error_rate,
                metrics::ERROR_THRESHOLD_M,
                100.0 * metrics::FAILED_SURVEY_ERROR_RATE
            ),
            Warning::Unexplained { poses, unexplained_share } => write!(
                f,
                "poses {}–{}: {:.0} % of the strong echoes are not explained by the map; the estimate there is unreliable",
                poses.start,
                poses.end.saturating_sub(1),
                100.0 * unexplained_share
            ),
        }
    }
}

/// How many relative constraints an estimate used and rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Constraints {
    /// Constraints kept by the robust optimisation.
    pub used: usize,
    /// Constraints it rejected as outliers.
    pub rejected: usize,
}

/// An estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Which algorithm made it.
    pub algorithm: Algorithm,
    /// Positions x̂_t, m.
    pub x: Vec<f64>,
    /// Marginal standard deviations, m.
    pub sigma: Vec<f64>,
    /// Per pose, the probability that it lies more than the error threshold (0.5 m) from x̂
    /// (`metrics::off_probability`): its mean is the error rate the estimate expects of
    /// itself. Echo-slam's is the mixture of its competing associations (see
    /// `echo_slam::run`); the other algorithms' is their Gaussian σ's.
    pub off_probability: Vec<f64>,
    /// Pipe sections (the paper's Advanced only).
    pub sections: Vec<Range<usize>>,
    /// The (x, l) probability map (the paper's Advanced only).
    pub map: Option<ProbabilityMap>,
    /// Mapped features (algorithms that map).
    pub features: Vec<MappedFeature>,
    /// Relative constraints (echoes, for echo-slam) used and rejected.
    pub constraints: Constraints,
    /// What the user should know about the estimate.
    pub warnings: Vec<Warning>,
}

impl Estimate {
    fn new(algorithm: Algorithm, n: usize) -> Self {
        Estimate {
            algorithm,
            x: Vec::new(),
            sigma: Vec::new(),
            off_probability: Vec::new(),
            sections: vec![Range { start: 0, end: n }],
            map: None,
            features: Vec::new(),
            constraints: Constraints::default(),
            warnings: Vec::new(),
        }
    }

    /// The error rate the estimate expects of itself: the mean over its poses of
    /// [`Estimate::off_probability`] (0 without poses).
    pub fn expected_error_rate(&self) -> f64 {
        self.off_probability.iter().sum::<f64>() / self.off_probability.len().max(1) as f64
    }

    /// Whether the algorithm makes a map (its features are then worth scoring).
    pub fn maps(&self) -> bool {
        matches!(self.algorithm, Algorithm::EchoSlam | Algorithm::Advanced)
    }
}

/// Per pose, the chance of an error beyond the threshold under a Gaussian of each σ.
fn gaussian_off_probability(sigma: &[f64]) -> Vec<f64> {
    sigma.iter().map(|&s| metrics::off_probability(&[(1.0, 0.0)], s)).collect()
}

/// Settings of the paper's two algorithms (Advanced and Simple).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PaperSettings {
    /// Sections (Algorithm 2).
    pub sections: SectionSettings,
    /// Static-echo classification.
    pub class: ClassSettings,
    /// Relations (eq. 10).
    pub relations: RelationSettings,
    /// Robust optimisation.
    pub gnc: GncSettings,
    /// Longest lateral considered by the (x, l) hypotheses, m (default 10).
    pub max_lateral_m: f64,
    /// The paper's algorithms use only echoes at least this strong, relative to the strongest
    /// of their recording (default 0.25; see the module docs of [`advanced`]).
    pub min_echo_amplitude: f64,
}

impl Default for PaperSettings {
    fn default() -> Self {
        Self {
            sections: SectionSettings::default(),
            class: ClassSettings::default(),
            relations: RelationSettings::default(),
            gnc: GncSettings::default(),
            max_lateral_m: 10.0,
            min_echo_amplitude: 0.25,
        }
    }
}

/// Settings of every algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Settings {
    /// The paper's Advanced and Simple algorithms.
    pub paper: PaperSettings,
    /// The joint echo SLAM.
    pub echo_slam: echo_slam::EchoSlamSettings,
}

/// Settings that passed [`Settings::check`]: the only kind a [`Localizer`] takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckedSettings(Settings);

impl Settings {
    /// Checks every setting once; the message names it.
    pub fn check(self) -> Result<CheckedSettings> {
        let bad = |m: String| Err(LocalizeError::Input(m));
        let p = &self.paper;
        if !(p.max_lateral_m.is_finite() && p.max_lateral_m > 0.0) {
            return bad(format!("paper.max_lateral_m must be a positive number of m, got {}", p.max_lateral_m));
        }
        if !(0.0..=1.0).contains(&p.min_echo_amplitude) {
            return bad(format!("paper.min_echo_amplitude must lie in [0, 1], got {}", p.min_echo_amplitude));
        }
        let ratio_ok = p.relations.min_ratio.is_finite() && p.relations.min_ratio >= 1.0;
        let threshold_ok = p.gnc.threshold.is_finite() && p.gnc.threshold > 0.0;
        if p.relations.max_gap == 0 || !ratio_ok || !threshold_ok {
            return bad("paper.relations.max_gap must be ≥ 1, min_ratio ≥ 1 and gnc.threshold > 0".into());
        }
        self.echo_slam.check().map_err(LocalizeError::Input)?;
        Ok(CheckedSettings(self))
    }
}

impl CheckedSettings {
    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.0
    }
}

/// Runs the algorithms with one set of checked settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Localizer {
    settings: Settings,
}

impl Default for Localizer {
    fn default() -> Self {
        Self::new(Settings::default().check().expect("the default settings pass their own checks"))
    }
}

impl Localizer {
    /// A localizer with `settings`.
    pub fn new(settings: CheckedSettings) -> Self {
        Self { settings: settings.0 }
    }

    /// The settings it runs with.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Runs `algorithm` on `input`. `truth` (true positions and feature positions) is needed
    /// only by the loop-closure baseline.
    pub fn localize(&self, input: &Input, algorithm: Algorithm, truth: Option<&baselines::LoopClosureTruth>) -> Result<Estimate> {
        Ok(self.localize_with_model(input, algorithm, truth)?.0)
    }

    /// [`Localizer::localize`], and for echo-slam the model the estimate was made with, for a
    /// later check against a reference ([`Localizer::check_echo_slam`]); `None` for the other
    /// algorithms and for a survey echo-slam had nothing to solve in.
    pub fn localize_with_model(
        &self,
        input: &Input,
        algorithm: Algorithm,
        truth: Option<&baselines::LoopClosureTruth>,
    ) -> Result<(Estimate, Option<echo_slam::Model>)> {
        input.check()?;
        let (bounded, capped) = input.bounded();
        let input = &bounded;
        let n = input.echoes.len();
        let mut est = Estimate::new(algorithm, n);
        if capped > 0 {
            est.warnings.push(Warning::EchoesCapped { poses: capped });
        }
        if n == 1 && matches!(algorithm, Algorithm::EchoSlam | Algorithm::Advanced | Algorithm::Simple) {
            est.x = vec![input.start_m];
            est.sigma = vec![PRIOR_SIGMA_M];
            est.warnings.push(Warning::SinglePose);
            est.off_probability = gaussian_off_probability(&est.sigma);
            return Ok((est, None));
        }
        let s = &self.settings;
        let mut model = None;
        match algorithm {
            Algorithm::Odometry => {
                est.x = input.dead_reckoning();
                est.sigma = (0..n).map(|t| input.sigma_u_m * (t as f64).sqrt()).collect();
            }
            Algorithm::OdometryEnds => {
                if input.end_m.is_none() {
                    est.warnings.push(Warning::FarEndUnknown);
                }
                (est.x, est.sigma) = baselines::odometry_with_ends(input);
            }
            Algorithm::LoopClosure => {
                let t = truth.ok_or_else(|| {
                    LocalizeError::Input("the loop-closure baseline emulates perfect recognition and needs the truth (truth.json)".into())
                })?;
                (est.x, est.sigma) = baselines::loop_closure(input, t)?;
            }
            Algorithm::Simple => simple::run(input, &s.paper, &mut est),
            Algorithm::Advanced => advanced::run(input, &s.paper, &mut est),
            Algorithm::EchoSlam => model = echo_slam::run(input, &s.echo_slam, &mut est),
        }
        if est.off_probability.len() != est.x.len() {
            est.off_probability = gaussian_off_probability(&est.sigma);
        }
        let expected_error_rate = est.expected_error_rate();
        if expected_error_rate > metrics::FAILED_SURVEY_ERROR_RATE {
            est.warnings.push(Warning::Unreliable { expected_error_rate });
        }
        Ok((est, model))
    }

    /// Whether echo-slam's `model` of `input` (from [`Localizer::localize_with_model`]) finds
    /// the trajectory `reference` (the truth, in a benchmark) likelier than its estimate
    /// ([`echo_slam::check_against`]); `None` when `reference` is not one finite position per
    /// pose.
    pub fn check_echo_slam(
        &self,
        input: &Input,
        model: &echo_slam::Model,
        reference: &[f64],
    ) -> Result<Option<echo_slam::LikelihoodCheck>> {
        input.check()?;
        Ok(echo_slam::check_against(&input.bounded().0, model, reference))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement_model::PipeMap;

    fn long_map() -> PipeMap {
        PipeMap::new(vec![0.0, 11.0, 24.5, 38.0, 52.5, 64.0, 75.0], vec![0.0, 2.0, 3.5, 1.5, 5.0, 2.5, 0.0])
    }

    /// Positions 0.5, 3.0, … with an irregular step, and odometry off by ±0.4 m per step.
    pub(crate) fn drive() -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..29).map(|t| 0.5 + 2.5 * t as f64 + 0.3 * ((t * 7 % 5) as f64 - 2.0) / 2.0).collect();
        let u = x.windows(2).enumerate().map(|(t, w)| w[1] - w[0] + if t % 2 == 0 { 0.4 } else { -0.35 }).collect();
        (x, u)
    }

    fn input(echoes: Vec<Vec<f64>>, u: Vec<f64>, start: f64) -> Input {
        Input::without_amplitudes(echoes, u, ECHO_RESOLUTION_M, 0.5, start, None, 75.0)
    }

    /// An estimate that expects more of its poses off than the failed share says so, with the
    /// rate it expects; one that expects less does not.
    #[test]
    fn an_estimate_that_expects_to_fail_says_so() {
        let (x, u) = drive();
        let echoes = vec![Vec::new(); x.len()];
        let drifting = Localizer::default().localize(&input(echoes.clone(), u.clone(), x[0]), Algorithm::Odometry, None).unwrap();
        let claim = drifting.expected_error_rate();
        // σu = 0.5 m over 28 steps: most poses have σ above 0.5 m.
        assert!(claim > 0.5, "{claim}");
        assert!(drifting.warnings.contains(&Warning::Unreliable { expected_error_rate: claim }), "{:?}", drifting.warnings);
        let steady = Input { sigma_u_m: 0.01, ..input(echoes, u, x[0]) };
        let sure = Localizer::default().localize(&steady, Algorithm::Odometry, None).unwrap();
        assert!(sure.expected_error_rate() < metrics::FAILED_SURVEY_ERROR_RATE);
        assert!(!sure.warnings.iter().any(|w| matches!(w, Warning::Unreliable { .. })), "{:?}", sure.warnings);
    }

    /// Noise-free measurements give the true trajectory and map, with both echo algorithms.
    #[test]
    fn noise_free_measurements_give_the_true_trajectory() {
        let (x, u) = drive();
        let echoes: Vec<Vec<f64>> = x.iter().map(|&p| long_map().expected(p, true)).collect();
        for alg in [Algorithm::Advanced, Algorithm::EchoSlam] {
            let est = Localizer::default().localize(&input(echoes.clone(), u.clone(), x[0]), alg, None).unwrap();
            for (t, (a, b)) in est.x.iter().zip(&x).enumerate() {
                assert!((a - b).abs() < 1e-3, "{}: pose {t}: {a} vs {b}", alg.name());
            }
            assert!(est.warnings.is_empty(), "{}: {:?}", alg.name(), est.warnings);
            // The map finds the laterals at their (x, l).
            for (&m, &l) in long_map().positions_m.iter().zip(&long_map().lateral_lengths_m).filter(|(_, l)| **l > 0.0) {
                assert!(
                    est.features.iter().any(|f| (f.x_m - m).abs() < 0.2 && (f.l_m - l).abs() < 0.2),
                    "{}: lateral at {m} m ({l} m) not mapped: {:?}",
                    alg.name(),
                    est.features
                );
            }
        }
    }

    /// Thousands of copies of one distance, and duplicates under a huge σu (inputs that once
    /// took minutes), are merged before the algorithms see them: the result equals that of the
    /// merged echoes, and an echo set beyond the cap keeps its strongest echoes and warns.
    #[test]
    fn duplicate_echoes_are_merged_and_oversized_sets_capped() {
        let (x, u) = drive();
        let clean: Vec<Vec<f64>> = x.iter().map(|&p| long_map().expected(p, true)).collect();
        let copies: Vec<Vec<f64>> = clean.iter().map(|z| z.iter().flat_map(|&d| std::iter::repeat_n(d, 40)).collect()).collect();
        let mut noisy = Input::without_amplitudes(copies, u.clone(), 0.1, 50.0, x[0], None, 75.0);
        let merged = Input { echoes: clean.clone(), amplitudes: clean.iter().map(|z| vec![1.0; z.len()]).collect(), ..noisy.clone() };
        for alg in [Algorithm::Advanced, Algorithm::EchoSlam, Algorithm::Simple] {
            let a = Localizer::default().localize(&noisy, alg, None).unwrap();
            let b = Localizer::default().localize(&merged, alg, None).unwrap();
            assert_eq!(a.x, b.x, "{}", alg.name());
        }
        noisy.echoes[0] = (0..5000).map(|k| 0.5 + k as f64 * 0.01).collect();
        noisy.amplitudes[0] = (0..5000).map(|k| if k == 4321 { 2.0 } else { 1.0 }).collect();
        let (b, capped) = noisy.bounded();
        assert_eq!((capped, b.echoes[0].len()), (1, MAX_ECHOES_PER_POSE));
        assert!(b.echoes[0].contains(&(0.5 + 4321.0 * 0.01)), "the strongest echo was dropped");
        assert!(b.echoes[0].windows(2).all(|w| w[0] < w[1]));
        let e = Localizer::default().localize(&noisy, Algorithm::EchoSlam, None).unwrap();
        assert!(e.warnings.contains(&Warning::EchoesCapped { poses: 1 }), "{:?}", e.warnings);
        // Every pose beyond the cap, all clutter, σu wider than the range: every algorithm
        // gives finite positions and σ for every pose (the worst case of the benchmarks).
        let clutter: Vec<Vec<f64>> =
            (0..6).map(|t| (0..300).map(|k| ((t * 7919 + k * 104_729) % 75_000) as f64 / 1000.0).collect()).collect();
        let worst = Input::without_amplitudes(clutter, vec![2.5; 5], 0.1, 50.0, 0.5, None, 75.0);
        for alg in Algorithm::ALL.into_iter().filter(|a| *a != Algorithm::LoopClosure) {
            let e = Localizer::default().localize(&worst, alg, None).unwrap();
            assert_eq!(e.x.len(), 6, "{}", alg.name());
            assert!(e.x.iter().chain(&e.sigma).all(|v| v.is_finite()), "{}: {:?}", alg.name(), e.x);
        }
    }

    #[test]
    fn odometry_baselines_by_hand() {
        let (x, u) = drive();
        let mut inp = input(vec![Vec::new(); x.len()], u.clone(), x[0]);
        let loc = Localizer::default();
        let odo = loc.localize(&inp, Algorithm::Odometry, None).unwrap();
        assert!((odo.x[3] - (x[0] + u[0] + u[1] + u[2])).abs() < 1e-12);
        inp.end_m = Some(x[x.len() - 1]);
        let ends = loc.localize(&inp, Algorithm::OdometryEnds, None).unwrap();
        assert!((ends.x[x.len() - 1] - x[x.len() - 1]).abs() < 1e-9);
        let lc = baselines::LoopClosureTruth { positions_m: x.clone(), features_m: long_map().positions_m, range_m: 1.5 };
        let e = loc.localize(&inp, Algorithm::LoopClosure, Some(&lc)).unwrap();
        assert_eq!(e.x.len(), x.len());
        assert!(loc.localize(&inp, Algorithm::LoopClosure, None).unwrap_err().to_string().contains("truth"));
    }

    #[test]
    fn bad_input_is_an_error_or_a_documented_fallback() {
        let (x, u) = drive();
        let loc = Localizer::default();
        // No echoes at all: odometry, with a warning.
        let none = loc.localize(&input(vec![Vec::new(); x.len()], u.clone(), x[0]), Algorithm::Advanced, None).unwrap();
        assert!(none.warnings.contains(&Warning::NoEchoConstraint), "{:?}", none.warnings);
        assert!((none.x[1] - (x[0] + u[0])).abs() < 1e-9);
        // A single pose: the known start.
        for alg in [Algorithm::Advanced, Algorithm::EchoSlam] {
            let one = loc.localize(&input(vec![vec![3.0]], Vec::new(), 0.5), alg, None).unwrap();
            assert_eq!(one.x, vec![0.5]);
            assert_eq!(one.warnings, vec![Warning::SinglePose]);
        }
        // All echoes false: no panic, a trajectory of the right length.
        let junk: Vec<Vec<f64>> = (0..x.len()).map(|t| (0..6).map(|k| ((t * 31 + k * 17) % 73) as f64 + 0.37).collect()).collect();
        for alg in [Algorithm::Advanced, Algorithm::EchoSlam] {
            let e = loc.localize(&input(junk.clone(), u.clone(), x[0]), alg, None).unwrap();
            assert_eq!(e.x.len(), x.len());
        }
        // Odometry of the wrong length, and NaN.
        let e = loc.localize(&input(vec![Vec::new(); x.len()], u[1..].to_vec(), x[0]), Algorithm::Advanced, None).unwrap_err().to_string();
        assert!(e.contains("odometry has 27 steps") && e.contains("29 poses"), "{e}");
        let mut bad = vec![vec![1.0]; x.len()];
        bad[4] = vec![f64::NAN];
        let e = loc.localize(&input(bad, u.clone(), x[0]), Algorithm::Simple, None).unwrap_err().to_string();
        assert!(e.contains("pose 4") && e.contains("not a number ≥ 0"), "{e}");
        // A σz finer than the resolution echoes are merged at is refused by name.
        let mut fine = input(junk.clone(), u.clone(), x[0]);
        fine.sigma_z_m = 1e-9;
        let e = loc.localize(&fine, Algorithm::Advanced, None).unwrap_err().to_string();
        assert!(e.contains("sigma_z_m") && e.contains("echo resolution"), "{e}");
        // A step of 1e20 m is a unit error, refused by name; one of 1e5 m is localized
        // without a map as wide as the step (the map is sparse).
        let mut far = u.clone();
        far[3] = 1e20;
        let e = loc.localize(&input(junk.clone(), far.clone(), x[0]), Algorithm::Advanced, None).unwrap_err().to_string();
        assert!(e.contains("odometry") && e.contains("are the units metres"), "{e}");
        far[3] = 1e5;
        for alg in Algorithm::ALL.into_iter().filter(|a| *a != Algorithm::LoopClosure) {
            let e = loc.localize(&input(junk.clone(), far.clone(), x[0]), alg, None).unwrap();
            assert!(e.x.iter().chain(&e.sigma).all(|v| v.is_finite()), "{}", alg.name());
            assert!(e.map.as_ref().is_none_or(|m| m.cells().count() < 1_000_000), "{}", alg.name());
        }
        let e = Settings { paper: PaperSettings { min_echo_amplitude: 2.0, ..PaperSettings::default() }, ..Settings::default() }
            .check()
            .unwrap_err()
            .to_string();
        assert!(e.contains("min_echo_amplitude"), "{e}");
    }
}
