//! Localization along a pipe from echoes and odometry (paper Section III-E).
//!
//! * **Advanced** (the journal's PGO2nd, Algorithm 1): sections ([`crate::sections`]) →
//!   static-echo classification ([`classification`]) → (x, l) hypotheses ([`features`]) →
//!   relative poses by correlation ([`relations`](mod@relations)) → robust pose-graph optimisation
//!   ([`crate::pose_graph`]) → the (x, l) map ([`map`]).
//! * **Simple** (PGO1st): relative poses from the 1-D correlation of mirrored echo sets
//!   {−ξ, ξ}, the same robust optimisation; no sections, no static-echo handling.
//! * Baselines: odometry only; odometry with the end priors; and an idealised loop-closure
//!   method emulating perfect short-range vision (it needs the truth).
//!
//! Priors: the start position x₀ is always known (the robot enters at a manhole); the far end
//! is optional (`end_m`): the preprint assumes both ends known, the journal only x₀.
//!
//! Beyond the paper, both echo algorithms run one refinement pass: with the first solution,
//! relations are searched again in a narrow window around the estimated shift (± 3·0.3 m) and
//! between poses up to twice as far apart, and the graph is solved again. This is iterated data
//! association (as in ICP); it removes the wide odometry window's ambiguity once the trajectory
//! is roughly right, and it can only use constraints that the echoes support.
//!
//! Two more departures are for echo sets detected in recordings, which are much richer than
//! the paper's measurement model: the caller keeps only echoes at least [`MIN_ECHO_AMPLITUDE`]
//! of the strongest (weak joint echoes repeat every joint spacing and multiply chance
//! coincidences), and relations between poses in different sections must be more
//! unambiguous ([`relations::RelationSettings::cross_section_ratio`]: a lateral returns every
//! echo that passes it a second time, its length later). [`Settings::measurement_model`] turns
//! the second off for the measurement-level evaluation, whose model has no such ghosts.

pub mod baselines;
pub mod classification;
pub mod features;
pub mod map;
pub mod metrics;
pub mod relations;

use crate::dataset::echoes::Echoes;
use crate::dataset::survey::Survey;
use crate::pose_graph::gnc::{GncSettings, solve_robust};
use crate::pose_graph::{Edge, PoseGraph, Prior};
use crate::sections::{SectionSettings, partition, section_graph};
use crate::{LocalizeError, Result};
use classification::{ClassSettings, classify};
use features::{Hypothesis, hypotheses};
use map::{MappedFeature, ProbabilityMap, estimate_map, map_features};
use relations::{RelationSettings, View, relations};
use std::ops::Range;

/// What the localizer is given.
#[derive(Debug, Clone, PartialEq)]
pub struct Input {
    /// Echo distances ξ_t per pose, m.
    pub echoes: Vec<Vec<f64>>,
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

impl Input {
    /// The localizer's input from a survey manifest and its echoes (those at least
    /// `min_amplitude` of the strongest of their recording). The sensing range is the route
    /// length plus [`crate::sensing::RANGE_MARGIN_M`].
    pub fn from_dataset(survey: &Survey, echoes: &Echoes, priors: Priors, min_amplitude: f64) -> Result<Self> {
        if echoes.recordings.len() != survey.recordings.len() {
            return Err(LocalizeError::Input(format!(
                "the echoes list {} recordings but survey.toml lists {}",
                echoes.recordings.len(),
                survey.recordings.len()
            )));
        }
        Ok(Input {
            echoes: echoes.distance_sets_above(min_amplitude),
            odometry: survey.odometry(),
            sigma_z_m: survey.sigma_z_m,
            sigma_u_m: survey.sigma_u_m,
            start_m: survey.start_position_m,
            end_m: if priors == Priors::StartAndEnd { survey.end_position_m } else { None },
            range_m: survey.route_length_m + crate::sensing::RANGE_MARGIN_M,
        })
    }

    /// Checks lengths and values; the message names the field.
    pub fn check(&self) -> Result<()> {
        let bad = |m: String| Err(LocalizeError::Input(m));
        if self.echoes.is_empty() {
            return bad("no poses: the echo list is empty".into());
        }
        if self.odometry.len() + 1 != self.echoes.len() {
            return bad(format!(
                "odometry has {} steps but there are {} poses (expected {})",
                self.odometry.len(),
                self.echoes.len(),
                self.echoes.len() - 1
            ));
        }
        if let Some(t) = self.odometry.iter().position(|u| !u.is_finite()) {
            return bad(format!("odometry step {} is not a finite number", t + 1));
        }
        for (t, z) in self.echoes.iter().enumerate() {
            if let Some(v) = z.iter().find(|v| !v.is_finite()) {
                return bad(format!("pose {t}: echo distance {v} is not a finite number"));
            }
        }
        for (name, v) in [("sigma_z_m", self.sigma_z_m), ("range_m", self.range_m)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be a positive number, got {v}"));
            }
        }
        if !(self.sigma_u_m.is_finite() && self.sigma_u_m >= 0.0) {
            return bad(format!("sigma_u_m must be a number ≥ 0, got {}", self.sigma_u_m));
        }
        if !self.start_m.is_finite() || self.end_m.is_some_and(|e| !e.is_finite()) {
            return bad("the start and end positions must be finite numbers".into());
        }
        Ok(())
    }

    /// Dead reckoning from the start.
    pub fn dead_reckoning(&self) -> Vec<f64> {
        let mut x = vec![self.start_m];
        for u in &self.odometry {
            x.push(x[x.len() - 1] + u);
        }
        x
    }

    fn sigma_u(&self) -> f64 {
        self.sigma_u_m.max(1e-3)
    }
}

/// The algorithms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Algorithm {
    /// PGO2nd.
    Advanced,
    /// PGO1st.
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
    pub const ALL: [Algorithm; 5] =
        [Algorithm::Advanced, Algorithm::Simple, Algorithm::Odometry, Algorithm::OdometryEnds, Algorithm::LoopClosure];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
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

/// Settings of the echo algorithms. The defaults are for echo sets detected in recordings;
/// [`Settings::measurement_model`] gives those for the paper's measurement-level simulator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Settings {
    /// Sections (Algorithm 2).
    pub sections: SectionSettings,
    /// Static-echo classification.
    pub class: ClassSettings,
    /// Relations (eq. 10).
    pub relations: RelationSettings,
    /// Robust optimisation.
    pub gnc: GncSettings,
    /// Longest lateral considered by the (x, l) hypotheses, m (default 10).
    pub max_lateral_m: Option<f64>,
}

impl Settings {
    /// Settings for echo sets from the paper's measurement model (eqs. 6–8, the sweeps of
    /// Figs. 7–8 and Table II): pairs across a section boundary are held to the same
    /// ambiguity ratio as the others. That model has no lateral-detour ghosts (a lateral adds
    /// its far-end echo only), so the stricter cross-section test of the defaults
    /// ([`relations::RelationSettings::cross_section_ratio`]) only loses true relations there:
    /// with it, Table II's median error rate at σu = 2 m rises from 0 to 0.25.
    pub fn measurement_model() -> Self {
        let mut s = Self::default();
        s.relations.cross_section_ratio = s.relations.min_ratio;
        s
    }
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
    /// Pipe sections (Advanced only).
    pub sections: Vec<Range<usize>>,
    /// The probability map (Advanced only).
    pub map: Option<ProbabilityMap>,
    /// Mapped features (Advanced only).
    pub features: Vec<MappedFeature>,
    /// Relative constraints used and rejected by GNC.
    pub constraints: (usize, usize),
    /// Fallbacks taken.
    pub warnings: Vec<String>,
}

/// The localizer uses only echoes at least this strong, relative to the strongest echo of
/// their recording (`echoes.json` amplitudes). The front end detects down to the paper's
/// 0.02, which is right for scoring detections, but the weak echoes are joints (about 0.03 of
/// a manhole's echo, and periodic: every joint spacing) and reverberation of high order. They
/// add many chance coincidences to the correlations; on networks/lab.toml from WAVs (48
/// surveys) dropping echoes below 0.25 takes Advanced's mean error rate from 0.11 to 0.01.
/// Measurement-level echo sets carry amplitude 1 and are unaffected.
pub const MIN_ECHO_AMPLITUDE: f64 = 0.25;

const DEFAULT_MAX_LATERAL_M: f64 = 10.0;
/// Standard deviation of a known position, m.
const PRIOR_SIGMA_M: f64 = 1e-6;
/// How far beyond the driven span the map reaches, m.
const MAP_MARGIN_M: f64 = 2.0;
/// Echoes two poses share within this many σz are left out of their correlation (see
/// [`relations::View::Lateral`]).
const COMMON_GATE_SIGMAS: f64 = 3.0;
/// Prediction uncertainty of the two relation-search rounds around the current estimate, m.
const REFINE_SIGMAS_M: [f64; 2] = [1.0, 0.3];

fn base_graph(input: &Input, with_end: bool) -> PoseGraph {
    let n = input.echoes.len();
    let mut g = PoseGraph { n, ..Default::default() };
    for (t, &u) in input.odometry.iter().enumerate() {
        g.fixed.push(Edge { i: t, j: t + 1, value: u, sigma: input.sigma_u() });
    }
    g.priors.push(Prior { t: 0, value: input.start_m, sigma: PRIOR_SIGMA_M });
    if let (true, Some(e)) = (with_end, input.end_m) {
        g.priors.push(Prior { t: n - 1, value: e, sigma: PRIOR_SIGMA_M });
    }
    g
}

/// Robustly solves odometry plus echo relations: relations in the windows odometry allows,
/// then rounds of relation search around the current estimate, each solved with GNC (see the
/// module docs).
fn echo_pose_graph(
    input: &Input,
    echoes: &[Vec<f64>],
    view: View,
    section_of: Option<&[usize]>,
    s: &Settings,
    warnings: &mut Vec<String>,
) -> (Vec<f64>, Vec<f64>, (usize, usize)) {
    let su = input.sigma_u();
    let mut x = input.dead_reckoning();
    let mut current: Option<(Vec<f64>, Vec<f64>, (usize, usize))> = None;
    let rounds =
        [(None, s.relations.max_gap), (Some(REFINE_SIGMAS_M[0]), s.relations.max_gap), (Some(REFINE_SIGMAS_M[1]), 2 * s.relations.max_gap)];
    let rounds_len = rounds.len();
    for (pass, (sd, gap)) in rounds.into_iter().enumerate() {
        let prior = x.clone();
        // First round: the odometry's own uncertainty, σu·√(j − i); then a fixed σ around the estimate.
        let pred = move |i: usize, j: usize| (prior[j] - prior[i], sd.unwrap_or(su * ((j - i) as f64).sqrt()));
        let rel = relations(echoes, view, input.sigma_z_m, &pred, section_of, &RelationSettings { max_gap: gap, ..s.relations });
        let mut g = base_graph(input, true);
        g.robust = rel.iter().map(|r| Edge { i: r.i, j: r.j, value: r.shift_m, sigma: r.sigma_m }).collect();
        match solve_robust(&g, s.gnc, pass + 1 == rounds_len) {
            Some(sol) => {
                let rejected = sol.weights.iter().filter(|&&w| w == 0.0).count();
                x = sol.solution.x.clone();
                current = Some((sol.solution.x, sol.solution.sigma, (g.robust.len() - rejected, rejected)));
            }
            None => {
                warnings.push(format!("pass {}: the pose graph is singular; keeping the previous estimate", pass + 1));
                break;
            }
        }
    }
    match current {
        Some(mut c) if c.2.0 > 0 => {
            if c.1.len() != c.0.len() {
                // A later round failed before the marginals were computed: report dead-reckoning σ.
                c.1 = (0..c.0.len()).map(|t| su * (t as f64).sqrt()).collect();
            }
            c
        }
        _ => {
            warnings.push("no echo constraint passed the tests: falling back to odometry with the known ends".into());
            let b = baselines::odometry_with_ends(input);
            (b.0, b.1, (0, 0))
        }
    }
}

/// Runs `algorithm`. `truth` (true positions and feature positions) is needed only by the
/// loop-closure baseline.
pub fn localize(input: &Input, algorithm: Algorithm, s: &Settings, truth: Option<&baselines::LoopClosureTruth>) -> Result<Estimate> {
    input.check()?;
    let n = input.echoes.len();
    let mut warnings = Vec::new();
    let mut est = Estimate {
        algorithm,
        x: Vec::new(),
        sigma: Vec::new(),
        sections: vec![0..n],
        map: None,
        features: Vec::new(),
        constraints: (0, 0),
        warnings: Vec::new(),
    };
    let max_lateral = s.max_lateral_m.unwrap_or(DEFAULT_MAX_LATERAL_M);
    if n == 1 && matches!(algorithm, Algorithm::Advanced | Algorithm::Simple) {
        warnings.push("a single pose: its position is the known start".into());
        est.x = vec![input.start_m];
        est.sigma = vec![PRIOR_SIGMA_M];
        est.warnings = warnings;
        return Ok(est);
    }
    match algorithm {
        Algorithm::Odometry => {
            est.x = input.dead_reckoning();
            est.sigma = (0..n).map(|t| input.sigma_u_m * (t as f64).sqrt()).collect();
        }
        Algorithm::OdometryEnds => {
            if input.end_m.is_none() {
                warnings.push("the far end is not known: odometry-ends equals odometry".into());
            }
            (est.x, est.sigma) = baselines::odometry_with_ends(input);
        }
        Algorithm::LoopClosure => {
            let t = truth.ok_or_else(|| {
                LocalizeError::Input("the loop-closure baseline emulates perfect recognition and needs the truth (truth.json)".into())
            })?;
            (est.x, est.sigma) = baselines::loop_closure(input, t)?;
        }
        Algorithm::Simple => {
            (est.x, est.sigma, est.constraints) = echo_pose_graph(input, &input.echoes, View::Mirrored, None, s, &mut warnings);
        }
        Algorithm::Advanced => {
            let graph = section_graph(&input.echoes, &input.odometry, input.sigma_z_m, input.range_m, &s.sections);
            let sections = partition(&graph, &s.sections);
            let classified = classify(&input.echoes, &sections, input.sigma_z_m, &s.class);
            let view = View::Lateral { max_lateral_m: max_lateral, common_gate_m: COMMON_GATE_SIGMAS * input.sigma_z_m };
            let section_of: Vec<usize> = sections.iter().enumerate().flat_map(|(k, r)| r.clone().map(move |_| k)).collect();
            (est.x, est.sigma, est.constraints) =
                echo_pose_graph(input, &classified.first_order, view, Some(&section_of), s, &mut warnings);
            let feats: Vec<Vec<Hypothesis>> = {
                use rayon::prelude::*;
                classified.first_order.par_iter().map(|z| hypotheses(z, max_lateral)).collect()
            };
            // The map covers the driven span and MAP_MARGIN_M beyond it (the end manholes).
            let lo = est.x.iter().copied().fold(f64::INFINITY, f64::min) - MAP_MARGIN_M;
            let hi = est.x.iter().copied().fold(f64::NEG_INFINITY, f64::max) + MAP_MARGIN_M;
            let map = estimate_map(&est.x, &feats, &sections, input.sigma_z_m, lo, hi, max_lateral, input.range_m);
            est.features = map_features(&map, 0.3);
            est.map = Some(map);
            est.sections = sections;
        }
    }
    est.warnings = warnings;
    Ok(est)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement_model::PipeMap;

    fn long_map() -> PipeMap {
        PipeMap::new(vec![0.0, 11.0, 24.5, 38.0, 52.5, 64.0, 75.0], vec![0.0, 2.0, 3.5, 1.5, 5.0, 2.5, 0.0])
    }

    /// Positions 0.5, 3.0, … with an irregular step, and odometry off by ±0.4 m per step.
    fn drive() -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..29).map(|t| 0.5 + 2.5 * t as f64 + 0.3 * ((t * 7 % 5) as f64 - 2.0) / 2.0).collect();
        let u = x.windows(2).enumerate().map(|(t, w)| w[1] - w[0] + if t % 2 == 0 { 0.4 } else { -0.35 }).collect();
        (x, u)
    }

    fn input(echoes: Vec<Vec<f64>>, u: Vec<f64>, start: f64) -> Input {
        Input { echoes, odometry: u, sigma_z_m: 1e-4, sigma_u_m: 0.5, start_m: start, end_m: None, range_m: 75.0 }
    }

    #[test]
    fn noise_free_measurements_give_the_true_trajectory() {
        let (x, u) = drive();
        let echoes: Vec<Vec<f64>> = x.iter().map(|&p| long_map().expected(p, true)).collect();
        let est = localize(&input(echoes, u, x[0]), Algorithm::Advanced, &Settings::default(), None).unwrap();
        for (t, (a, b)) in est.x.iter().zip(&x).enumerate() {
            assert!((a - b).abs() < 1e-6, "pose {t}: {a} vs {b}");
        }
        assert!(est.warnings.is_empty(), "{:?}", est.warnings);
        // The map finds the laterals at their (x, l).
        for (&m, &l) in long_map().positions_m.iter().zip(&long_map().lateral_lengths_m).filter(|(_, l)| **l > 0.0) {
            assert!(
                est.features.iter().any(|f| (f.x_m - m).abs() < 0.2 && (f.l_m - l).abs() < 0.2),
                "lateral at {m} m ({l} m) not mapped: {:?}",
                est.features
            );
        }
    }

    #[test]
    fn odometry_baselines_by_hand() {
        let (x, u) = drive();
        let mut inp = input(vec![Vec::new(); x.len()], u.clone(), x[0]);
        let odo = localize(&inp, Algorithm::Odometry, &Settings::default(), None).unwrap();
        assert!((odo.x[3] - (x[0] + u[0] + u[1] + u[2])).abs() < 1e-12);
        inp.end_m = Some(x[x.len() - 1]);
        let ends = localize(&inp, Algorithm::OdometryEnds, &Settings::default(), None).unwrap();
        assert!((ends.x[x.len() - 1] - x[x.len() - 1]).abs() < 1e-9);
        let lc = baselines::LoopClosureTruth { positions_m: x.clone(), features_m: long_map().positions_m, range_m: 1.5 };
        let e = localize(&inp, Algorithm::LoopClosure, &Settings::default(), Some(&lc)).unwrap();
        assert_eq!(e.x.len(), x.len());
        assert!(localize(&inp, Algorithm::LoopClosure, &Settings::default(), None).unwrap_err().to_string().contains("truth"));
    }

    #[test]
    fn bad_input_is_an_error_or_a_documented_fallback() {
        let (x, u) = drive();
        // No echoes at all: odometry, with a warning.
        let none = localize(&input(vec![Vec::new(); x.len()], u.clone(), x[0]), Algorithm::Advanced, &Settings::default(), None).unwrap();
        assert!(none.warnings.iter().any(|w| w.contains("falling back to odometry")), "{:?}", none.warnings);
        assert!((none.x[1] - (x[0] + u[0])).abs() < 1e-9);
        // A single pose: the known start.
        let one = localize(&input(vec![vec![3.0]], Vec::new(), 0.5), Algorithm::Advanced, &Settings::default(), None).unwrap();
        assert_eq!(one.x, vec![0.5]);
        // All echoes false: no panic, a trajectory of the right length.
        let junk: Vec<Vec<f64>> = (0..x.len()).map(|t| (0..6).map(|k| ((t * 31 + k * 17) % 73) as f64 + 0.37).collect()).collect();
        let e = localize(&input(junk, u.clone(), x[0]), Algorithm::Advanced, &Settings::default(), None).unwrap();
        assert_eq!(e.x.len(), x.len());
        // Odometry of the wrong length, and NaN.
        let e = localize(&input(vec![Vec::new(); x.len()], u[1..].to_vec(), x[0]), Algorithm::Advanced, &Settings::default(), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("odometry has 27 steps") && e.contains("29 poses"), "{e}");
        let mut bad = vec![vec![1.0]; x.len()];
        bad[4] = vec![f64::NAN];
        let e = localize(&input(bad, u, x[0]), Algorithm::Simple, &Settings::default(), None).unwrap_err().to_string();
        assert!(e.contains("pose 4") && e.contains("not a finite number"), "{e}");
    }
}
