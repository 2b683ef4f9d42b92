//! **echo-slam**: joint estimation of the robot's poses and of the reflectors its echoes come
//! from, with a generative model of the echo sets and calibrated uncertainty.
//!
//! ## The echo model
//! In a network of pipes carrying plane waves, an echo's path leaves the robot, reflects at a
//! sequence of features, and returns. Its one-way distance is ξ = (first leg + last leg +
//! inner legs)/2. The inner legs (between reflections, through laterals and detours) do not
//! depend on where the robot is, because the robot is transparent to the wave. So, as long as
//! the robot stays between the same features:
//! * if the first and last reflections lie on the **same side** of the robot, both legs change
//!   with x together and ξ = |x − p| for a fixed virtual point p: a *point*. Direct echoes of
//!   manholes and junctions (p = m), lateral far ends (p = m ± l), detour copies (p = m + l
//!   beyond a lateral), the images of a feature in a manhole (p = 2m₁ − m₂), echoes of any order;
//! * if they lie on **opposite sides**, one leg grows as the other shrinks and ξ is constant: a
//!   *static* echo (the paper's second-order echoes, and their higher orders).
//!
//! This is exact, not an approximation: every detected echo is a point, a static or clutter.
//! A point changes only where the robot crosses a feature (a far end that was ahead appears
//! behind, a detour copy vanishes). Ghost echoes are therefore not outliers to reject but
//! landmarks in their own right, each consistent with the true trajectory. What goes wrong
//! with pairwise correlations — a lateral's detour copies lining up with the direct echoes of
//! the next pose at a shift of exactly l — becomes, here, a choice between two associations of
//! the same echoes, one of which the odometry and the later poses reject.
//!
//! ## The algorithm
//! 1. **Sequential pass** ([`filter`]): pose by pose, a beam of hypotheses; each scores the
//!    new pose's position over the odometry window by the likelihood of its echoes under the
//!    hypothesis' tracks (each echo explained at most once, the rest by a clutter density: a
//!    likelihood ratio, not a count) and keeps the distinct local maxima as competing children.
//!    Unexplained echoes are born as tentative points ahead and behind and as a static; motion
//!    confirms one ([`tracks`]). A hit's likelihood includes its amplitude against the
//!    track's (a reflector's echo keeps its strength from pose to pose; see
//!    [`filter`]), and a confirmed track that is missed becomes likelier to be gone (its
//!    existence; [`tracks::Track::miss`]), at the rate of ending the first solution shows.
//!    The candidates are the passes around the odometry and around the first solution and
//!    one that drives the survey backwards, from the known end or from the first solution's
//!    (it meets first what the forward passes meet last, and they meet the end only at the
//!    last pose); the likeliest wins. With the end known,
//!    each hypothesis's score adds the end's log-density under the joint solve of its
//!    association from the start alone ([`batch::end_evidence`]), not the pass's own fit
//!    of the last pose: the pass places tracks in its lineage's frame, which drifts.
//! 2. **Joint solve** ([`batch`]): the best hypothesis' poses and point tracks as one sparse
//!    linear least-squares problem, one factor per echo, solved robustly (GNC-TLS), then every
//!    echo re-assigned to the solved map and solved again; the echo noise is estimated from how
//!    the echoes of tracks heard at neighbouring poses move against each other.
//! 3. **Uncertainty**: the marginal σ of each pose from the selected inverse of the joint
//!    information matrix; the competing hypotheses the searches kept make the position a
//!    mixture (each weighted by its tempered likelihood, see
//!    [`EchoSlamSettings::evidence_temperature`]; each component a Gaussian of the joint
//!    solve's σ). The reported σ is half the half-width of the interval around the estimate
//!    that holds 95.45 % of the mixture ([`mixture_sigma`]); the mixture also gives each
//!    pose's probability of lying more than 0.5 m from the estimate
//!    (`Estimate::off_probability`): a mixture is two-humped where the associations disagree,
//!    which one σ cannot say. Warnings mark poses where another association is nearly as
//!    likely, where the echoes move the robot far from its odometry, and where strong echoes
//!    are left unexplained.
//! 4. **Map** ([`interpret`]): the reflectors and laterals the point tracks reveal, with σ.
//!
//! Its settings are the same for echoes detected in recordings and for the measurement
//! model's: both are echo sets, and the model above covers both.

pub mod batch;
pub mod detection;
pub mod filter;
pub mod interpret;
pub mod tracks;

use super::metrics::{ERROR_THRESHOLD_M, FAILED_SURVEY_ERROR_RATE, mixture_sigma, off_probability};
use super::{Constraints, Estimate, Input, Warning};

/// Settings of echo-slam.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EchoSlamSettings {
    /// Hypotheses the sequential pass keeps (default 8).
    pub beam: usize,
    /// Children per hypothesis and pose: local maxima of the pose score (default 3).
    pub modes_per_step: usize,
    /// Children closer than this many σz are one (the better kept) (default 0.5).
    pub dedupe_sigmas: f64,
    /// A local maximum this many nats below the best is not a child (default 12).
    pub mode_drop: f64,
    /// Half-width of the pose search window in σu (default 4).
    pub window_sigmas: f64,
    /// Largest half-width of the window, m (default 25).
    pub max_window_m: f64,
    /// Most grid points of the pose search (default 4000).
    pub max_grid: usize,
    /// Association gate in σ (default 3); also the truncation of the robust loss.
    pub gate_sigmas: f64,
    /// Prior probability of each of a newborn echo's three interpretations (default 0.3).
    pub tentative_existence: f64,
    /// When the strict pass explains less than this share of the echoes, a lenient pass joins
    /// the candidates (default 1/3; see [`filter::Search::lenient`]).
    pub bootstrap_share: f64,
    /// Prior probability that the mirror of a vanished point in a crossed reflector exists
    /// (default 0.5: the point was a lateral's far end or something the crossing hid; see
    /// [`tracks::Track::mirror`]).
    pub mirror_existence: f64,
    /// Longest lateral whose far end the crossing of its junction explains, m (default 10).
    pub max_lateral_m: f64,
    /// Spread of a track's echo log-amplitudes about their mean, nats (default 0.5: echoes of
    /// one reflector keep their amplitude to within a few tens of per cent from pose to pose;
    /// see [`filter`]'s amplitude ratio).
    pub amplitude_sigma: f64,
    /// Share of a track's echoes whose amplitude is as random as clutter's: arrivals that
    /// interfere (default 0.1).
    pub amplitude_outlier: f64,
    /// Probability that a track predicted in range is heard, as the first pass assumes it and
    /// for a track whose amplitude is not known yet (default 0.8); the later passes take it
    /// from the detection curve the first pass's solution shows ([`detection`]).
    pub detection_probability: f64,
    /// Probability that a confirmed track's echo path survives from one pose to the next, as
    /// the first pass assumes it (default 0.9; see [`tracks::Track::miss`]); the later passes
    /// use the rate the first pass's solution shows.
    pub track_survival: f64,
    /// A reflector last heard within this distance can be crossed, hiding the copies of
    /// features beyond it, m (default 3).
    pub crossing_approach_m: f64,
    /// Echoes (birth included) that confirm a tentative track (default 3).
    pub confirm_hits: u32,
    /// Motion since birth that confirms a track, m (default 0.3): below it, a point and a static
    /// predict the same echo.
    pub confirm_motion_m: f64,
    /// Predicted poses a confirmed track may go unheard before it retires (default 3).
    pub max_misses: u32,
    /// Uncertainty of the start reflector's position, m (default 0.3: the end corrections of manholes
    /// and open ends move their echoes by a few tenths of a metre).
    pub start_reflector_sigma_m: f64,
    /// How far the virtual points a crossed reflector shows from its two sides may differ from
    /// their expected separation, m (default 0.3): a blockage echoes from its near face, a
    /// manhole with its end correction (the expected separation: [`batch`]).
    pub reflector_width_sigma_m: f64,
    /// Most tracks one hypothesis holds (default 600): a bound for pathological echo sets.
    pub max_tracks: usize,
    /// Rounds of re-association after the first joint solve (default 2).
    pub reassociation_rounds: usize,
    /// Competing hypotheses within this many tempered nats of the best widen σ (default 10).
    pub ambiguity_nats: f64,
    /// A child this many nats below the best child of its pose does not carry on (default 100:
    /// `ambiguity_nats` × `evidence_temperature`, below which a competitor no longer widens σ).
    /// Without a bound, a lineage shifted rigidly from the truth, as likely at every pose but
    /// the first few, waits in the beam and can drift ahead (see [`filter`]).
    pub beam_drop_nats: f64,
    /// The echoes of one pose are not independent evidence: images, detour copies and statics
    /// repeat the same few reflectors, so the likelihood overstates how much better one
    /// association is than another. The weights of the competing hypotheses that widen σ use
    /// the log-likelihood difference divided by this (default 10, chosen on the tuning set so
    /// that the share of pose errors within 2σ came near 0.95; it changes σ and the expected
    /// error rate, never the estimate).
    pub evidence_temperature: f64,
    /// Poses with a larger probability than this of lying farther than the error threshold
    /// (0.5 m) from the estimate are warned of as ambiguous (default 0.3).
    pub ambiguity_warning_probability: f64,
    /// An odometry step the estimate departs from by more than this many σu is warned of (default 4).
    pub odometry_warning_sigmas: f64,
    /// Point tracks with at least this many echoes are considered for the map (default 3).
    pub map_min_hits: usize,
    /// Features closer than this are one; also the lateral-pairing tolerance, m (default 0.5).
    pub map_tolerance_m: f64,
}

impl Default for EchoSlamSettings {
    fn default() -> Self {
        Self {
            beam: 8,
            modes_per_step: 3,
            dedupe_sigmas: 0.5,
            mode_drop: 12.0,
            window_sigmas: 4.0,
            max_window_m: 25.0,
            max_grid: 4000,
            gate_sigmas: 3.0,
            tentative_existence: 0.3,
            bootstrap_share: 1.0 / 3.0,
            mirror_existence: 0.5,
            max_lateral_m: 10.0,
            amplitude_sigma: 0.5,
            amplitude_outlier: 0.1,
            detection_probability: 0.8,
            track_survival: 0.9,
            crossing_approach_m: 3.0,
            confirm_hits: 3,
            confirm_motion_m: 0.3,
            max_misses: 3,
            start_reflector_sigma_m: 0.3,
            reflector_width_sigma_m: 0.3,
            max_tracks: 600,
            reassociation_rounds: 2,
            ambiguity_nats: 10.0,
            beam_drop_nats: 100.0,
            evidence_temperature: 10.0,
            ambiguity_warning_probability: 0.3,
            odometry_warning_sigmas: 4.0,
            map_min_hits: 3,
            map_tolerance_m: 0.5,
        }
    }
}

impl EchoSlamSettings {
    /// Checks the ranges; the message names the setting.
    pub fn check(&self) -> Result<(), String> {
        let pos =
            |v: f64, name: &str| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(format!("echo_slam.{name} must be positive, got {v}")) };
        if self.beam == 0 || self.modes_per_step == 0 || self.max_grid < 3 || self.max_tracks == 0 {
            return Err("echo_slam.beam, modes_per_step and max_tracks must be ≥ 1, max_grid ≥ 3".into());
        }
        pos(self.mode_drop, "mode_drop")?;
        pos(self.dedupe_sigmas, "dedupe_sigmas")?;
        pos(self.window_sigmas, "window_sigmas")?;
        pos(self.max_window_m, "max_window_m")?;
        pos(self.gate_sigmas, "gate_sigmas")?;
        pos(self.amplitude_sigma, "amplitude_sigma")?;
        pos(self.confirm_motion_m, "confirm_motion_m")?;
        pos(self.ambiguity_nats, "ambiguity_nats")?;
        pos(self.beam_drop_nats, "beam_drop_nats")?;
        pos(self.evidence_temperature, "evidence_temperature")?;
        pos(self.odometry_warning_sigmas, "odometry_warning_sigmas")?;
        pos(self.map_tolerance_m, "map_tolerance_m")?;
        pos(self.crossing_approach_m, "crossing_approach_m")?;
        pos(self.max_lateral_m, "max_lateral_m")?;
        pos(self.start_reflector_sigma_m, "start_reflector_sigma_m")?;
        pos(self.reflector_width_sigma_m, "reflector_width_sigma_m")?;
        for (v, name) in [
            (self.tentative_existence, "tentative_existence"),
            (self.mirror_existence, "mirror_existence"),
            (self.detection_probability, "detection_probability"),
            (self.track_survival, "track_survival"),
            (self.amplitude_outlier, "amplitude_outlier"),
            (self.bootstrap_share, "bootstrap_share"),
            (self.ambiguity_warning_probability, "ambiguity_warning_probability"),
        ] {
            if !(v > 0.0 && v < 1.0) {
                return Err(format!("echo_slam.{name} must lie in (0, 1), got {v}"));
            }
        }
        if self.confirm_hits < 2 {
            return Err("echo_slam.confirm_hits must be at least 2".into());
        }
        Ok(())
    }
}

/// The input with each pose's echoes sorted by distance (their amplitudes alongside), as the
/// association's searches need.
fn sorted(input: &Input) -> Input {
    let mut out = input.clone();
    for (z, a) in out.echoes.iter_mut().zip(out.amplitudes.iter_mut()) {
        let mut pairs: Vec<(f64, f64)> = z.iter().copied().zip(a.iter().copied()).collect();
        pairs.sort_by(|p, q| p.0.total_cmp(&q.0));
        (*z, *a) = pairs.into_iter().unzip();
    }
    out
}

/// Per-step uncertainty of a guided search around a reference trajectory, m.
const GUIDE_SIGMA_M: f64 = 0.3;

/// What the first solution shows of the model's parameters: the echo noise, the rate at
/// which echo paths end (in the settings), and the density of echoes no existing track
/// explains; the later passes score with them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Parameters {
    sigma_z: f64,
    settings: EchoSlamSettings,
    shown: filter::Shown,
}

impl Parameters {
    /// The best lineage of a pass over `input` under these parameters that follows
    /// `reference`, each pose within ±`window_sigmas`·σz of x_{t−1} plus the reference's step:
    /// the trajectory scored as every candidate is.
    fn follow(&self, input: &Input, reference: &[f64]) -> Option<filter::Hypothesis> {
        let along = filter::Around::Guided { reference, sigma_m: 0.0 };
        pass(input, self.sigma_z, along, Some(self.shown), &self.settings).into_iter().next()
    }
}

/// The first pass's solution and the parameters it shows.
struct Fitted {
    first: batch::Solved,
    params: Parameters,
}

/// The first pass, at the survey's nominal σz, and its solution's parameters; `None` when it
/// finds nothing to solve.
fn fit(input: &Input, s: &EchoSlamSettings) -> Option<Fitted> {
    let sz0 = input.sigma_z_m;
    let first = pass(input, sz0, filter::Around::Odometry, None, s).first().and_then(|best| batch::solve(input, best, sz0, s))?;
    let settings = EchoSlamSettings { track_survival: survival(input, &first, s.track_survival), ..*s };
    let shown = filter::Shown {
        new_echoes_per_m: new_echo_density(input, &first),
        detection: detection::Detection::fit(&detection_trials(input, &first)),
    };
    Some(Fitted { params: Parameters { sigma_z: first.sigma_z_m, settings, shown }, first })
}

/// The candidates under the fitted parameters, best first: a pass around the odometry, one
/// around the first solution, and the trajectory a pass finds driving the survey backwards,
/// traced forwards; the most likely wins (the likelihood, not the search, decides between
/// them). They are independent, so they run side by side.
fn candidates(input: &Input, f: &Fitted) -> Vec<filter::Hypothesis> {
    let (sigma_z, shown, s) = (f.params.sigma_z, Some(f.params.shown), &f.params.settings);
    let guided = filter::Around::Guided { reference: &f.first.x, sigma_m: GUIDE_SIGMA_M };
    let ((mut hyps, guided), backwards) = rayon::join(
        || {
            rayon::join(
                || positions_only_but_best(pass(input, sigma_z, filter::Around::Odometry, shown, s)),
                || positions_only_but_best(pass(input, sigma_z, guided, shown, s)),
            )
        },
        || from_the_end(input, &f.params, f.first.x[f.first.x.len() - 1]),
    );
    hyps.extend(guided);
    hyps.extend(backwards);
    hyps.sort_by(|a, b| b.score.total_cmp(&a.score));
    hyps
}

/// The best trajectory of a pass over the survey driven backwards (poses in reverse order at
/// −x), scored as every candidate is: by a pass forwards that follows it
/// ([`Parameters::follow`]). Backwards, the pass meets first the echoes the forward passes
/// meet last, so a wrong early choice of theirs (the first step taken to an image of the start
/// reflector, a rigid shift at the first junction) is one it would make, if at all, at its own
/// end, with its map built; and with both ends known the end enters forwards only at the last
/// pose, after the beam has chosen. With the end known the backward pass starts there and
/// ends at the known start; with the end unknown it starts from `first_end`, the first
/// solution's last pose, and knows no end: only its steps matter, for the follower traces
/// them from the known start. No reflector is known at its start: the manhole beyond the end
/// pose is not given.
fn from_the_end(input: &Input, params: &Parameters, first_end: f64) -> Option<filter::Hypothesis> {
    let end = input.end_m.unwrap_or(first_end);
    let mut reversed = input.clone();
    reversed.echoes.reverse();
    reversed.amplitudes.reverse();
    reversed.odometry.reverse();
    let known_start = input.end_m.map(|_| -input.start_m);
    (reversed.start_m, reversed.end_m, reversed.start_reflector_m) = (-end, known_start, None);
    let back = pass(&reversed, params.sigma_z, filter::Around::Odometry, Some(params.shown), &params.settings).into_iter().next()?;
    let reference: Vec<f64> = back.x.iter().rev().map(|v| -v).collect();
    params.follow(input, &reference)
}

/// The model an estimate was made with, kept for a check against a reference
/// ([`check_against`]): the parameters the first pass's solution showed, and the winning
/// candidate's log-likelihood ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    params: Parameters,
    best_nats: f64,
}

/// Runs echo-slam on `input` into `est`; the model it was made with, `None` when the first
/// pass finds nothing to solve (the estimate is then odometry's).
pub fn run(input: &Input, s: &EchoSlamSettings, est: &mut Estimate) -> Option<Model> {
    let input = &sorted(input);
    let Some(fitted) = fit(input, s) else {
        fallback(input, est);
        return None;
    };
    let hyps = candidates(input, &fitted);
    let (sigma_z, s) = (fitted.params.sigma_z, &fitted.params.settings);
    let best = &hyps[0];
    let model = Model { params: fitted.params, best_nats: best.score };
    let Some(solved) = batch::solve(input, best, sigma_z, s) else {
        fallback(input, est);
        return Some(model);
    };
    let n = input.echoes.len();
    // The competing hypotheses make each pose's position a mixture, each weighted by its
    // tempered likelihood relative to the best; σ is read from the mixture's 95 % interval.
    let tau = s.evidence_temperature;
    let competing: Vec<&filter::Hypothesis> = hyps[1..].iter().filter(|h| (best.score - h.score) / tau <= s.ambiguity_nats).collect();
    let weights: Vec<f64> = competing.iter().map(|h| ((h.score - best.score) / tau).exp()).collect();
    let total = 1.0 + weights.iter().sum::<f64>();
    // Per pose, the probability that it lies more than the error threshold from the estimate
    // (the competing hypotheses' weight there), and their farthest placement.
    let mut p_off = vec![0.0_f64; n];
    let mut spread = vec![0.0_f64; n];
    // Per pose, the mixture's components (weight, offset from the estimate): the best
    // association's, and each competitor's.
    let mut components: Vec<Vec<(f64, f64)>> = vec![vec![(1.0 / total, 0.0)]; n];
    for (h, w) in competing.iter().zip(&weights) {
        for t in 0..n {
            let d = h.x[t] - best.x[t];
            components[t].push((w / total, d));
            if d.abs() > ERROR_THRESHOLD_M {
                p_off[t] += w / total;
                spread[t] = spread[t].max(d.abs());
            }
        }
    }
    est.off_probability = components.iter().zip(&solved.sigma).map(|(c, &sigma)| off_probability(c, sigma)).collect();
    est.sigma = components.iter().zip(&solved.sigma).map(|(c, &sigma)| mixture_sigma(c, sigma)).collect();
    for r in runs(&p_off, |v| v > s.ambiguity_warning_probability) {
        let m = spread[r.clone()].iter().copied().fold(0.0, f64::max);
        est.warnings.push(Warning::Ambiguous { poses: r, spread_m: m });
    }
    for t in 1..n {
        let sig = ((solved.x[t] - solved.x[t - 1]) - input.odometry[t - 1]).abs() / input.sigma_u();
        if sig > s.odometry_warning_sigmas {
            est.warnings.push(Warning::OdometryDisagrees { pose: t, sigmas: sig });
        }
    }
    let explained = explained_share(input, &solved);
    for r in runs(&explained, |v| v < 0.5) {
        let mean = explained[r.clone()].iter().sum::<f64>() / r.len() as f64;
        est.warnings.push(Warning::Unexplained { poses: r, unexplained_share: 1.0 - mean });
    }
    if solved.used == 0 {
        est.warnings.push(Warning::NoEchoConstraint);
    }
    if solved.thinned > 0 {
        est.warnings.push(Warning::MapThinned { tracks: solved.thinned });
    }
    est.features = interpret::features(&solved, s.map_min_hits, s.map_tolerance_m);
    est.x = solved.x;
    est.constraints = Constraints { used: solved.used, rejected: solved.rejected };
    Some(model)
}

/// A pass's hypotheses, best first, with the association dropped from all but the best: the
/// others only widen σ, by their positions and scores, and on a long survey each association
/// holds every echo of every pose (some 20 MB at 3000 poses).
fn positions_only_but_best(mut hyps: Vec<filter::Hypothesis>) -> Vec<filter::Hypothesis> {
    for h in hyps.iter_mut().skip(1) {
        h.assignments = Vec::new();
        h.confirmed = Vec::new();
    }
    hyps
}

/// Why an estimate went wrong, as far as the model can tell: whether a trajectory that follows
/// a reference (the truth, in a benchmark) is likelier under echo-slam's own model than the
/// estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LikelihoodCheck {
    /// Log-likelihood ratio of the estimate's lineage against all-clutter, nats.
    pub estimate_nats: f64,
    /// The same for the likeliest lineage that follows the reference, nats.
    pub reference_nats: f64,
    /// Whether that lineage stayed within the error threshold (0.5 m) of the reference at
    /// all poses but a twentieth; when not, the reference has no lineage to score and the
    /// check says nothing.
    pub followed: bool,
}

impl LikelihoodCheck {
    /// The search lost a likelier trajectory: the reference was followed and scores higher.
    pub fn search_failed(&self) -> Option<bool> {
        self.followed.then_some(self.reference_nats > self.estimate_nats)
    }
}

/// Scores the trajectory `reference` against echo-slam's estimate of `input` under the `model`
/// the estimate was made with ([`run`]'s: the same fitted parameters): a pass guided along the
/// reference, each pose searched within ±`window_sigmas`·σz of the reference's step, against
/// the winning candidate. A reference likelier than the estimate is a failure of the search;
/// an estimate likelier than the truth, one of the model. `None` when `reference` is not one
/// finite position per pose.
pub fn check_against(input: &Input, model: &Model, reference: &[f64]) -> Option<LikelihoodCheck> {
    if reference.len() != input.echoes.len() || !reference.iter().all(|v| v.is_finite()) {
        return None;
    }
    let traced = model.params.follow(&sorted(input), reference)?;
    let off = traced.x.iter().zip(reference).filter(|(a, b)| (*a - *b).abs() > ERROR_THRESHOLD_M).count();
    Some(LikelihoodCheck {
        estimate_nats: model.best_nats,
        reference_nats: traced.score,
        followed: off as f64 <= FAILED_SURVEY_ERROR_RATE * reference.len() as f64,
    })
}

/// One echo path of a solution, a point track or a static: the (pose, echo) pairs it explains
/// and where it lies.
struct SolvedPath {
    heard: Vec<(usize, usize)>,
    /// A point's position, m; `None` for a static.
    point: Option<f64>,
    /// A static's distance, m (unused for a point).
    distance: f64,
}

impl SolvedPath {
    /// Its echo's distance from a robot at `x`: |p − x| for a point, the constant for a static.
    fn distance_from(&self, x: f64) -> f64 {
        self.point.map_or(self.distance, |p| (p - x).abs())
    }
}

/// The echo paths of `solved`: its point tracks, then its statics.
fn solved_paths(solved: &batch::Solved) -> impl Iterator<Item = SolvedPath> + '_ {
    let points = solved.tracks.iter().map(|t| SolvedPath {
        heard: t.observations.iter().map(|o| (o.pose, o.echo)).collect(),
        point: Some(t.p),
        distance: 0.0,
    });
    points.chain(solved.statics.iter().map(|(c, obs)| SolvedPath { heard: obs.clone(), point: None, distance: *c }))
}

/// The survival of echo paths from pose to pose that a solution shows: of the poses at which
/// a solved track (point or static, two echoes or more) was heard, the share after which it
/// was never heard again although still predicted in range. Tracks end where the robot
/// crosses what hides or creates them (manholes, junctions); those ends, where the robot
/// crossed a solved reflector, are the crossing model's to explain (the opacity mixture, the
/// points that may vanish; `filter`) and are not counted: counted here as well, they made
/// every miss between crossings cheap. Bounded to [`SURVIVAL_BOUNDS`];
/// `prior` when the solution has too few tracks to tell.
fn survival(input: &Input, solved: &batch::Solved, prior: f64) -> f64 {
    let n = input.echoes.len();
    let (mut heard, mut ended) = (0usize, 0usize);
    // Whether the robot crossed a solved reflector (a point heard from both sides) between
    // poses t and t + 1.
    let crossed = |t: usize| solved.tracks.iter().any(|c| c.width_m.is_some() && (c.p - solved.x[t]) * (c.p - solved.x[t + 1]) <= 0.0);
    for path in solved_paths(solved) {
        let poses = path.heard.iter().map(|h| h.0);
        let (Some(first), Some(last)) = (poses.clone().min(), poses.max()) else { continue };
        if path.heard.len() < 2 {
            continue;
        }
        heard += last - first + 1;
        if last + 1 < n && !crossed(last) && filter::in_range(path.distance_from(solved.x[last + 1]), input.range_m) {
            ended += 1;
        }
    }
    if heard < 20 {
        return prior;
    }
    (1.0 - ended as f64 / heard as f64).clamp(SURVIVAL_BOUNDS.0, SURVIVAL_BOUNDS.1)
}

/// Per path of `solved` (point track or static), how often it was heard at the poses between
/// its first and last echo where it could have been (predicted beyond the blanked zone and
/// within range), at the mean log-amplitude of its echoes: the trials a detection curve is
/// fitted to. The first and last echo are left out, since a path's span is cut at its hits.
fn detection_trials(input: &Input, solved: &batch::Solved) -> Vec<detection::Trials> {
    let mut out = Vec::new();
    for path in solved_paths(solved) {
        let mut obs = path.heard.clone();
        obs.sort_unstable();
        obs.dedup_by_key(|o| o.0);
        let (Some(&(first, _)), Some(&(last, _))) = (obs.first(), obs.last()) else { continue };
        if obs.len() < 2 {
            continue;
        }
        let log_amplitude = obs.iter().map(|&(t, i)| input.amplitudes[t][i].max(1e-6).ln()).sum::<f64>() / obs.len() as f64;
        // A static is taken as audible wherever its span runs (its distance does not change).
        let audible = |t: usize| path.point.is_none() || filter::in_range(path.distance_from(solved.x[t]), input.range_m);
        let trials = (first + 1..last).filter(|&t| audible(t)).count() as u32;
        let hits = obs[1..obs.len() - 1].iter().filter(|o| audible(o.0)).count() as u32;
        out.push(detection::Trials { log_amplitude, hits, trials });
    }
    out
}

/// The density of the echoes that no track heard at an earlier pose explains in a solution —
/// clutter, and the first echo of each path (a birth) — per metre of range: the mean over the
/// poses of their count (at least one) over the range. A hit's likelihood ratio q·N/λ weighs
/// the echo against what else could have produced it; that is this density, not that of every
/// echo of the pose (n/range, which the first pass starts from; see [`pass`]): on the measurement model's
/// echo sets (~40 echoes a pose over 75 m, one of them false) n/range understates every hit by
/// ln 20 ≈ 3 nats, the odometry then outweighs the echoes, and a 7.5 km route drifts (error
/// rate 1.00 at T = 3000 with the step score's sign error mended; see `results.md`). One density
/// for the survey, not one per pose: births and clutter arrive as a process along the route,
/// and a pose whose every echo the solution explains would otherwise set λ at one echo's.
fn new_echo_density(input: &Input, solved: &batch::Solved) -> f64 {
    let explained = explained_echoes(input, solved, false);
    let per_pose: Vec<f64> =
        explained.iter().map(|e| (e.iter().filter(|&&v| !v).count().max(1) as f64 / input.range_m).max(1e-3)).collect();
    per_pose.iter().sum::<f64>() / per_pose.len().max(1) as f64
}

/// Per pose and echo, whether a path of `solved` (a point track or a static) explains it; the
/// echoes a path took at the first pose it was heard at (its birth) count only when `births`.
fn explained_echoes(input: &Input, solved: &batch::Solved, births: bool) -> Vec<Vec<bool>> {
    let mut explained: Vec<Vec<bool>> = input.echoes.iter().map(|z| vec![false; z.len()]).collect();
    for path in solved_paths(solved) {
        let first = path.heard.iter().map(|h| h.0).min();
        for &(pose, echo) in path.heard.iter().filter(|h| births || Some(h.0) != first) {
            explained[pose][echo] = true;
        }
    }
    explained
}

/// The range of the fitted survival rate.
const SURVIVAL_BOUNDS: (f64, f64) = (0.8, 0.99);

/// The hypotheses of a pass that searches `around` the odometry or a reference. Strict
/// assignment cannot confirm a track where echoes are so dense that a tentative track's
/// likelihood ratio never beats its miss: its best hypothesis then explains almost nothing.
/// Before any solution (`shown` is `None`) that is first a matter of λ: the pass weighs each
/// hit against every echo of the pose (n/range, the most the density of new echoes can be),
/// which on the measurement model's echo sets (~40 a pose over 75 m) undervalues each hit by
/// some 3 nats; so where strict assignment explains too little, the pass is run at the
/// least the density can be, one new echo a pose (1/range), instead (scores under two values
/// of λ do not compare). On a survey longer than [`PILOT_POSES`] its first poses decide
/// ([`too_dense_for_every_echo_as_new`]): the density of echoes is a property of the network
/// and the front end, not of where along the route the robot is, and a strict pass that
/// explains nothing costs several times one that follows the echoes. Only where strict
/// assignment still explains too little does a lenient pass join. The rule is the same for
/// every search: a guided pass that stayed strict in echoes too dense for it would explain
/// nothing and drift.
fn pass(
    input: &Input,
    sigma_z: f64,
    around: filter::Around,
    shown: Option<filter::Shown>,
    s: &EchoSlamSettings,
) -> Vec<filter::Hypothesis> {
    let floor = filter::Shown { new_echoes_per_m: 1.0 / input.range_m, detection: None };
    let mut strict = filter::Search { around, lenient: false, shown };
    if shown.is_none() && too_dense_for_every_echo_as_new(input, sigma_z, around, s) {
        strict.shown = Some(floor);
    }
    let mut hyps = filter::run(input, sigma_z, strict, s);
    if strict.shown.is_none() && explains_too_little(&hyps, input, s) {
        strict.shown = Some(floor);
        hyps = filter::run(input, sigma_z, strict, s);
    }
    if explains_too_little(&hyps, input, s) {
        hyps.extend(filter::run(input, sigma_z, filter::Search { lenient: true, ..strict }, s));
        hyps.sort_by(|a, b| b.score.total_cmp(&a.score));
    }
    // The known end is weighed by the joint solve of each association, which moves the map
    // with the poses; the pass alone would judge it against tracks it placed in the
    // lineage's drifting frame.
    if input.end_m.is_some() {
        for h in hyps.iter_mut() {
            h.score += batch::end_evidence(input, h, sigma_z, s).unwrap_or(f64::NEG_INFINITY);
        }
        hyps.sort_by(|a, b| b.score.total_cmp(&a.score));
    }
    hyps
}

/// Poses of the pilot pass that decides, on a long survey, whether its echoes are too dense to
/// weigh each against all the echoes of its pose (see [`pass`]).
const PILOT_POSES: usize = 100;

/// Whether a strict pass over the first [`PILOT_POSES`] poses with echo noise `sigma_z`,
/// weighing each hit against every echo of its pose, explains too little; `false` for a survey
/// no longer than that (its own pass decides).
fn too_dense_for_every_echo_as_new(input: &Input, sigma_z: f64, around: filter::Around, s: &EchoSlamSettings) -> bool {
    let k = PILOT_POSES;
    if input.echoes.len() <= k {
        return false;
    }
    let pilot = Input {
        echoes: input.echoes[..k].to_vec(),
        amplitudes: input.amplitudes[..k].to_vec(),
        odometry: input.odometry[..k - 1].to_vec(),
        end_m: None,
        ..*input
    };
    let around = match around {
        filter::Around::Guided { reference, sigma_m } => filter::Around::Guided { reference: &reference[..k], sigma_m },
        filter::Around::Odometry => filter::Around::Odometry,
    };
    let hyps = filter::run(&pilot, sigma_z, filter::Search { around, lenient: false, shown: None }, s);
    explains_too_little(&hyps, &pilot, s)
}

/// Whether the best of `hyps` explains less than the bootstrap share of the echoes.
fn explains_too_little(hyps: &[filter::Hypothesis], input: &Input, s: &EchoSlamSettings) -> bool {
    hyps.first().is_none_or(|h| explained(h, input) < s.bootstrap_share)
}

/// The share of all echoes a hypothesis assigns to the tracks it confirmed.
fn explained(h: &filter::Hypothesis, input: &Input) -> f64 {
    let total: usize = input.echoes.iter().map(Vec::len).sum();
    let assigned = h.assignments.iter().flatten().filter(|a| h.confirmed.binary_search(&a.track).is_ok()).count();
    assigned as f64 / total.max(1) as f64
}

/// Echoes at least this strong count as strong in the consistency check.
const STRONG_ECHO: f64 = 0.25;

/// Per pose, the share of its strong echoes that the solved map explains.
fn explained_share(input: &Input, solved: &batch::Solved) -> Vec<f64> {
    let used = explained_echoes(input, solved, true);
    input
        .amplitudes
        .iter()
        .zip(&used)
        .map(|(a, u)| {
            let strong: Vec<bool> = a.iter().zip(u).filter(|(a, _)| **a >= STRONG_ECHO).map(|(_, u)| *u).collect();
            if strong.is_empty() { 1.0 } else { strong.iter().filter(|&&u| u).count() as f64 / strong.len() as f64 }
        })
        .collect()
}

/// The maximal runs of consecutive indices where `pred` holds.
fn runs(v: &[f64], pred: impl Fn(f64) -> bool) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    for (t, &x) in v.iter().enumerate() {
        match (pred(x), start) {
            (true, None) => start = Some(t),
            (false, Some(s)) => {
                out.push(s..t);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push(s..v.len());
    }
    out
}

/// No usable association: odometry with the known ends, and a warning.
fn fallback(input: &Input, est: &mut Estimate) {
    est.warnings.push(Warning::NoEchoConstraint);
    (est.x, est.sigma) = super::baselines::odometry_with_ends(input);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::{Algorithm, Localizer};

    /// Echo sets of a pipe from 0 to 30 m with manholes at its ends and a lateral of length
    /// `l` at `m`, with the detour copies the lateral adds: while the junction lies between
    /// the robot and a feature, that feature's echo returns a second time, l later. These
    /// copies line up with the next poses' direct echoes at a shift of exactly l — the
    /// consistent wrong association that misleads pairwise correlations.
    fn lateral_with_detours(x: f64, m: f64, l: f64) -> Vec<f64> {
        let reflectors = [0.0, m, 30.0];
        let mut z: Vec<f64> = reflectors.iter().map(|&r| (r - x).abs()).collect();
        z.push((m - x).abs() + l);
        for &r in &[0.0, 30.0] {
            if (r - m) * (x - m) < 0.0 {
                z.push((r - x).abs() + l);
            }
        }
        z.retain(|&d| d > 0.4);
        z.sort_by(f64::total_cmp);
        z
    }

    fn run(input: &Input) -> Estimate {
        Localizer::default().localize(input, Algorithm::EchoSlam, None).unwrap()
    }

    /// A survey of 14 poses 2.1 m apart along the pipe of [`lateral_with_detours`], its
    /// odometry off by `odometry_error` in turn, the last pose known when `end_known`: the true
    /// positions and the input.
    fn lateral_input(m: f64, l: f64, odometry_error: [f64; 4], end_known: bool) -> (Vec<f64>, Input) {
        let x: Vec<f64> = (0..14).map(|t| 0.5 + 2.1 * t as f64).collect();
        let u: Vec<f64> = x.windows(2).enumerate().map(|(t, w)| w[1] - w[0] + odometry_error[t % 4]).collect();
        let echoes: Vec<Vec<f64>> = x.iter().map(|&p| lateral_with_detours(p, m, l)).collect();
        let end = end_known.then_some(x[13]);
        let input = Input::without_amplitudes(echoes, u, 0.02, 0.5, x[0], end, 40.0);
        (x, input)
    }

    /// The beam's hypotheses are searched side by side: one thread and two give the same
    /// estimate to the bit, on a survey with clutter enough to keep several hypotheses.
    #[test]
    fn the_estimate_does_not_depend_on_the_thread_count() {
        let (_, mut input) = lateral_input(12.0, 2.2, [0.3, -0.2, 0.1, -0.4], false);
        let mut seed = 11_u64;
        for z in &mut input.echoes {
            for _ in 0..3 {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                z.push(0.5 + (seed >> 33) as f64 / (1u64 << 31) as f64 * 39.0);
            }
            z.sort_by(f64::total_cmp);
        }
        input.amplitudes = input.echoes.iter().map(|z| vec![1.0; z.len()]).collect();
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a thread pool");
            pool.install(|| run(&input))
        };
        let (one, two) = (on(1), on(2));
        assert_eq!(one.x, two.x);
        assert_eq!(one.sigma, two.sigma);
        assert_eq!(one.off_probability, two.off_probability);
    }

    /// [`lateral_input`] with x₀ only: the true positions and echo-slam's estimate.
    fn lateral_survey(m: f64, l: f64, odometry_error: [f64; 4]) -> (Vec<f64>, Estimate) {
        let (x, input) = lateral_input(m, l, odometry_error, false);
        (x, run(&input))
    }

    #[test]
    fn a_hit_is_weighed_against_the_echoes_no_earlier_track_explains() {
        // Four poses, range 10 m: a track heard at every pose (echo 0), a static first heard at
        // pose 1 (echo 1), and clutter.
        let echoes = vec![vec![1.0, 2.0, 3.0], vec![1.5, 2.0], vec![2.0, 2.0, 6.0], vec![3.0]];
        let input = Input::without_amplitudes(echoes, vec![0.5; 3], 0.1, 0.5, 0.0, None, 10.0);
        let track = batch::SolvedTrack {
            p: 0.0,
            sigma: 0.01,
            width_m: None,
            observations: (0..4).map(|pose| batch::Observation { pose, echo: 0, side: -1.0 }).collect(),
        };
        let solved = batch::Solved {
            x: vec![0.0; 4],
            sigma: vec![0.1; 4],
            tracks: vec![track],
            statics: vec![(2.0, vec![(1, 1), (2, 1)])],
            sigma_z_m: 0.1,
            used: 6,
            rejected: 0,
            thinned: 0,
        };
        // Pose 0: all three are new (the track's first echo is its birth); pose 1: the static's
        // birth; pose 2: the clutter at 6 m; pose 3: none, floored at one echo. The mean of
        // 3, 1, 1, 1 echoes over 10 m.
        let density = new_echo_density(&input, &solved);
        assert!((density - 0.15).abs() < 1e-12, "{density}");
    }

    #[test]
    fn the_truth_scores_as_the_estimate_that_found_it_and_the_ghost_shift_lower() {
        let (m, l) = (17.0, 2.2);
        let (x, input) = lateral_input(m, l, [0.3, -0.25, 0.1, -0.4], false);
        let mut est = Estimate::new(Algorithm::EchoSlam, x.len());
        let model = super::run(&input, &EchoSlamSettings::default(), &mut est).unwrap();
        // The estimate is the truth (the ghost test below): a lineage along the truth is the
        // estimate's own, and scores the same.
        let c = check_against(&input, &model, &x).unwrap();
        assert!(c.followed && (c.reference_nats - c.estimate_nats).abs() < 1.0, "{c:?}");
        // Shifted on by l past the junction, every echo still has a track to take (the ghost),
        // but the odometry and the lateral's far end say otherwise: the model prefers the
        // estimate, so a benchmark would call a survey that ended there a model failure.
        let ghost: Vec<f64> = x.iter().map(|&p| if p > m { p + l } else { p }).collect();
        let g = check_against(&input, &model, &ghost).unwrap();
        assert_eq!(g.search_failed(), Some(false), "{g:?}");
        assert!(g.reference_nats < c.estimate_nats - 5.0, "{g:?} vs {c:?}");
        // A reference that is not one finite position per pose has nothing to score.
        assert!(check_against(&input, &model, &x[1..]).is_none());
        let mut broken = x.clone();
        broken[3] = f64::NAN;
        assert!(check_against(&input, &model, &broken).is_none());
        // The model kept by the run is the one the check would fit again: same verdicts.
        let (again, kept) = Localizer::default().localize_with_model(&input, Algorithm::EchoSlam, None).unwrap();
        assert_eq!(again, est);
        assert_eq!(Localizer::default().check_echo_slam(&input, &kept.unwrap(), &ghost).unwrap(), Some(g));
        // A survey of one pose leaves no model to check against.
        let one = Input::without_amplitudes(vec![vec![1.0]], vec![], 0.02, 0.5, 0.5, None, 40.0);
        assert_eq!(Localizer::default().localize_with_model(&one, Algorithm::EchoSlam, None).unwrap().1, None);
    }

    #[test]
    fn driven_backwards_from_the_known_end_the_pass_finds_the_trajectory_the_forward_pass_does() {
        // The lateral survey with both ends known, its echoes noise-free: reversing the poses
        // and mirroring x must give back the true trajectory, scored forwards as the forward
        // pass scores its own (one trajectory, one likelihood).
        let (x, input) = lateral_input(17.0, 2.2, [0.3, -0.25, 0.1, -0.4], true);
        let input = sorted(&input);
        let f = fit(&input, &EchoSlamSettings::default()).unwrap();
        let back = from_the_end(&input, &f.params, f.first.x[f.first.x.len() - 1]).unwrap();
        for (t, (a, b)) in back.x.iter().zip(&x).enumerate() {
            assert!((a - b).abs() < 0.1, "pose {t}: {a:.2} vs {b:.2}");
        }
        let forward = pass(&input, f.params.sigma_z, filter::Around::Odometry, Some(f.params.shown), &f.params.settings).remove(0);
        assert!((back.score - forward.score).abs() < 1.0, "{} vs {}", back.score, forward.score);
        // With the end unknown the pass starts backwards from a guess of it, here 1.5 m off:
        // only its steps matter, and they give back the true trajectory.
        let open = Input { end_m: None, ..input };
        let guessed = from_the_end(&open, &f.params, x[x.len() - 1] + 1.5).unwrap();
        for (t, (a, b)) in guessed.x.iter().zip(&x).enumerate() {
            assert!((a - b).abs() < 0.1, "end unknown, pose {t}: {a:.2} vs {b:.2}");
        }
    }

    #[test]
    fn the_lateral_ghost_shift_is_rejected() {
        let (m, l) = (17.0, 2.2);
        let (x, est) = lateral_survey(m, l, [0.3, -0.25, 0.1, -0.4]);
        for (t, (a, b)) in est.x.iter().zip(&x).enumerate() {
            assert!((a - b).abs() < 0.1, "pose {t}: {a:.2} vs {b:.2} (a shift of l = {l} would be the ghost)");
        }
        // Right everywhere, and it says so: the ghost keeps a little weight past the junction,
        // but no pose claims a chance of 5 % to be off.
        assert!(est.off_probability.iter().all(|&p| p < 0.05), "{:?}", est.off_probability);
        assert!(
            est.features
                .iter()
                .any(|f| f.kind == crate::slam::map::FeatureKind::Lateral && (f.x_m - m).abs() < 0.3 && (f.l_m - l).abs() < 0.3),
            "{:?}",
            est.features
        );
    }

    #[test]
    fn a_manholes_end_corrections_do_not_shift_the_robot_past_it() {
        // A route through a manhole at 15 m whose chamber hides what lies beyond it: the robot
        // hears the start manhole and the intermediate one before it, the intermediate one and
        // the end manhole at 30 m after. Every manhole echoes with the pipe's end correction δ
        // on the robot's side, so the intermediate one's two faces lie 2δ apart as the echoes
        // see them. Odometry is exact but declared 0.5 m a step: a width taken as 0 would move
        // every pose past the manhole by some 0.7 × 2δ.
        let delta = 0.12;
        let x: Vec<f64> = (0..20).map(|t| 0.5 + 1.5 * t as f64).collect();
        let echoes: Vec<Vec<f64>> = x
            .iter()
            .map(|&p| {
                let mut z = if p < 15.0 { vec![p + delta, 15.0 - p + delta] } else { vec![p - 15.0 + delta, 30.0 - p + delta] };
                z.sort_by(f64::total_cmp);
                z
            })
            .collect();
        let u: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        let est = run(&Input::without_amplitudes(echoes, u, 0.02, 0.5, x[0], None, 40.0));
        for (t, (a, b)) in est.x.iter().zip(&x).enumerate() {
            assert!((a - b).abs() < 0.06, "pose {t}: {a:.3} vs {b:.3}");
        }
    }

    #[test]
    fn a_lateral_whose_far_end_is_blanked_at_the_crossing_is_followed() {
        // The pose after the junction lands 0.1 m before the lateral's far end seen from
        // before it (m + l), so the far end's echo is blanked there: the track of m + l cannot
        // be followed to its jump, and only its mirror m − l explains the far end from then on.
        // Odometry steps run 0.3 m short: a trajectory shifted on by l would pay 4σu at one step.
        for (m, l) in [(11.2, 2.0), (11.3, 3.5), (9.2, 1.8)] {
            let (x, est) = lateral_survey(m, l, [0.2, -0.3, 0.1, -0.2]);
            for (t, (a, b)) in est.x.iter().zip(&x).enumerate() {
                assert!((a - b).abs() < 0.1, "m {m}, l {l}, pose {t}: {a:.2} vs {b:.2}");
            }
        }
    }

    /// The localize bench's long route, short: a lateral (1–5 m long) every 8–16 m, the
    /// measurement model's echoes within 75 m with σz = 0.1 m, one missed and up to four
    /// clutter echoes a pose, steps of 2.5 m with σu = 0.5 m: some 40 echoes a pose, too dense
    /// for strict assignment. The input and the true positions.
    fn dense_route(poses: usize, seed: u64) -> (Input, Vec<f64>) {
        use rand::{RngExt, SeedableRng};
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let range = 75.0;
        let length = poses as f64 * 2.5 + 1.0;
        let (mut m, mut l) = (vec![0.0], vec![0.0]);
        while let Some(next) = Some(m[m.len() - 1] + 8.0 + rng.random::<f64>() * 8.0).filter(|&v| v < length) {
            m.push(next);
            l.push(1.0 + rng.random::<f64>() * 4.0);
        }
        let map = crate::measurement_model::PipeMap::new(m, l);
        let (z, u) = (Normal::new(0.0, 0.1).unwrap(), Normal::new(0.0, 0.5).unwrap());
        let x: Vec<f64> = (0..poses).map(|t| 0.5 + 2.5 * t as f64).collect();
        let echoes = x
            .iter()
            .map(|&p| {
                let mut e: Vec<f64> =
                    map.expected(p, true).into_iter().filter(|&d| d <= range).map(|d| (d + z.sample(&mut rng)).abs()).collect();
                e.swap_remove(rng.random_range(0..e.len()));
                e.extend((0..rng.random_range(0..=4)).map(|_| rng.random::<f64>() * range));
                e
            })
            .collect();
        let odometry = x.windows(2).map(|w| w[1] - w[0] + u.sample(&mut rng)).collect();
        (sorted(&Input::without_amplitudes(echoes, odometry, 0.1, 0.5, x[0], None, range)), x)
    }

    #[test]
    fn a_guided_pass_where_every_echo_counts_as_new_is_run_again_at_one_new_echo_a_pose() {
        let (input, x) = dense_route(120, 11);
        let s = EchoSlamSettings::default();
        let around = filter::Around::Guided { reference: &x, sigma_m: GUIDE_SIGMA_M };
        // The premise: strict assignment weighing each hit against every echo of the pose
        // explains almost nothing here.
        let strict = filter::run(&input, 0.1, filter::Search { around, lenient: false, shown: None }, &s);
        assert!(explained(&strict[0], &input) < s.bootstrap_share, "{}", explained(&strict[0], &input));
        let best = &pass(&input, 0.1, around, None, &s)[0];
        let worst = |h: &filter::Hypothesis| h.x.iter().zip(&x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        // So, the guided pass explained a tenth of the echoes and drifted 3.5 m off. Run again
        // at one new echo a pose, it follows the truth but for a rigid shift of up to the
        // guide's window that this test does not rule out (the start's weak anchoring;
        // docs/localization.md).
        assert!(explained(best, &input) > 0.5, "{}", explained(best, &input));
        assert!(worst(best) < 2.0, "{}", worst(best));
    }

    #[test]
    fn on_a_long_survey_the_first_poses_tell_whether_its_echoes_are_too_dense_for_every_echo_as_new() {
        let s = EchoSlamSettings::default();
        let every_echo_new = |input: &Input| {
            let search = filter::Search { around: filter::Around::Odometry, lenient: false, shown: None };
            explains_too_little(&filter::run(input, input.sigma_z_m, search, &s), input, &s)
        };
        // The long route's echo sets: the pilot says too dense, as the whole survey's pass does.
        let (dense, _) = dense_route(PILOT_POSES + 60, 13);
        assert!(too_dense_for_every_echo_as_new(&dense, dense.sigma_z_m, filter::Around::Odometry, &s));
        assert!(every_echo_new(&dense));
        // A pipe with a lateral and its detour copies, 0.19 m a step: not too dense, either way.
        let x: Vec<f64> = (0..PILOT_POSES + 60).map(|t| 0.5 + 0.18 * t as f64).collect();
        let u: Vec<f64> = x.windows(2).enumerate().map(|(t, w)| w[1] - w[0] + [0.05, -0.04][t % 2]).collect();
        let echoes: Vec<Vec<f64>> = x.iter().map(|&p| lateral_with_detours(p, 17.0, 2.2)).collect();
        let sparse = Input::without_amplitudes(echoes, u, 0.02, 0.1, x[0], None, 40.0);
        assert!(!too_dense_for_every_echo_as_new(&sparse, sparse.sigma_z_m, filter::Around::Odometry, &s));
        assert!(!every_echo_new(&sparse));
        // A survey no longer than the pilot decides by its own pass.
        let (short, _) = dense_route(PILOT_POSES, 13);
        assert!(!too_dense_for_every_echo_as_new(&short, short.sigma_z_m, filter::Around::Odometry, &s));
    }

    #[test]
    fn no_lineage_far_behind_the_best_is_carried_to_the_end() {
        // The search the first pass runs on these echo sets: strict, at one new echo a pose.
        let (input, _) = dense_route(120, 12);
        let floor = filter::Shown { new_echoes_per_m: 1.0 / input.range_m, detection: None };
        let search = filter::Search { around: filter::Around::Odometry, lenient: false, shown: Some(floor) };
        let behind = |s: &EchoSlamSettings| {
            let hyps = filter::run(&input, 0.1, search, s);
            hyps.iter().map(|h| hyps[0].score - h.score).fold(0.0, f64::max)
        };
        // Without the bound the beam carries lineages far behind the best; with it, none.
        let s = EchoSlamSettings::default();
        assert!(behind(&EchoSlamSettings { beam_drop_nats: f64::INFINITY, ..s }) > s.beam_drop_nats);
        assert!(behind(&s) <= s.beam_drop_nats);
    }

    #[test]
    fn the_survival_rate_counts_the_tracks_that_end_in_range() {
        // 20 poses a metre apart, sensing range 50 m. Ten reflectors ahead at 30–39 m: five
        // heard at poses 0–9 and never again although still in range (their paths ended), five
        // heard throughout; one behind at −46 m heard at poses 0–4 and then out of range (not
        // an end). Heard poses 50 + 100 + 5, ends 5.
        let n = 20;
        let x: Vec<f64> = (0..n).map(|t| t as f64).collect();
        let track = |p: f64, poses: std::ops::Range<usize>| batch::SolvedTrack {
            p,
            sigma: 0.01,
            width_m: None,
            observations: poses.map(|t| batch::Observation { pose: t, echo: 0, side: (p - x[t]).signum() }).collect(),
        };
        let mut tracks: Vec<batch::SolvedTrack> = (0..10).map(|k| track(30.0 + k as f64, if k < 5 { 0..10 } else { 0..n })).collect();
        tracks.push(track(-46.0, 0..5));
        let solved = batch::Solved {
            x: x.clone(),
            sigma: vec![0.1; n],
            tracks,
            statics: Vec::new(),
            sigma_z_m: 0.02,
            used: 0,
            rejected: 0,
            thinned: 0,
        };
        let input = Input::without_amplitudes(vec![vec![1.0]; n], vec![1.0; n - 1], 0.02, 0.5, 0.0, None, 50.0);
        assert!((survival(&input, &solved, 0.5) - (1.0 - 5.0 / 155.0)).abs() < 1e-12);
        // Too little to tell: the prior.
        let few = batch::Solved { tracks: solved.tracks[..1].to_vec(), ..solved.clone() };
        assert_eq!(survival(&input, &few, 0.5), 0.5);
        // A reflector at 9.5 heard from both sides: the five paths end where the robot crosses
        // it (what the crossing model charges), not at a rate per pose; none ends otherwise.
        let mut crossed = solved.clone();
        crossed.tracks.push(batch::SolvedTrack { width_m: Some(0.0), ..track(9.5, 5..15) });
        assert_eq!(survival(&input, &crossed, 0.5), SURVIVAL_BOUNDS.1);
    }

    #[test]
    fn a_detection_trial_is_a_pose_inside_a_paths_span_where_it_could_be_heard() {
        // A point at 10 heard at poses 0, 1, 3 and 5 of six, the robot at 0, 2, 4, 6, 9.8, 12:
        // the poses strictly inside its span are 1–4, of which pose 4 (0.2 m away) is blanked.
        // Trials 3 (poses 1, 2, 3), hits 2 (poses 1, 3), at the mean log-amplitude.
        let x = vec![0.0, 2.0, 4.0, 6.0, 9.8, 12.0];
        let poses = [0, 1, 3, 5];
        let amplitudes: Vec<Vec<f64>> = (0..6).map(|t| vec![0.1 * (t + 1) as f64]).collect();
        let mut input = Input::without_amplitudes(vec![vec![1.0]; 6], vec![2.0; 5], 0.02, 0.5, 0.0, None, 30.0);
        input.amplitudes = amplitudes.clone();
        let observations = poses.iter().map(|&pose| batch::Observation { pose, echo: 0, side: 1.0 }).collect();
        let solved = batch::Solved {
            x,
            sigma: vec![0.1; 6],
            tracks: vec![batch::SolvedTrack { p: 10.0, sigma: 0.01, width_m: None, observations }],
            statics: Vec::new(),
            sigma_z_m: 0.02,
            used: 0,
            rejected: 0,
            thinned: 0,
        };
        let trials = detection_trials(&input, &solved);
        let mean = poses.iter().map(|&t| amplitudes[t][0].ln()).sum::<f64>() / 4.0;
        assert_eq!(trials.len(), 1);
        assert_eq!((trials[0].hits, trials[0].trials), (2, 3));
        assert!((trials[0].log_amplitude - mean).abs() < 1e-12);
    }

    #[test]
    fn bad_echo_sets_give_a_result_and_say_so() {
        let x: Vec<f64> = (0..12).map(|t| 0.5 + 2.0 * t as f64).collect();
        let u: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        // No echoes: odometry, with the fallback's warning.
        let e = run(&Input::without_amplitudes(vec![Vec::new(); x.len()], u.clone(), 0.1, 0.5, x[0], None, 40.0));
        assert_eq!(e.x.len(), x.len());
        assert!(e.warnings.contains(&Warning::NoEchoConstraint), "{:?}", e.warnings);
        // Its claim is dead reckoning's: pose t's σ is σu√t, and from t = 1 on (σ = 0.5 m, one
        // threshold) at least 2·(1 − Φ(1)) = 0.32 of being off.
        assert_eq!(e.off_probability.len(), x.len());
        assert!(e.off_probability[0] < 1e-9 && e.off_probability[1..].iter().all(|&p| p > 0.317), "{:?}", e.off_probability);
        // All clutter: a result of the right length with finite σ.
        let junk: Vec<Vec<f64>> = (0..x.len()).map(|t| (0..15).map(|k| ((t * 37 + k * 23) % 97) as f64 * 0.41 + 0.5).collect()).collect();
        let e = run(&Input::without_amplitudes(junk, u.clone(), 0.1, 0.5, x[0], None, 40.0));
        assert_eq!(e.x.len(), x.len());
        assert!(e.sigma.iter().all(|s| s.is_finite()));
        // Odometry that contradicts every echo: the echoes of a robot that drives 2 m a step,
        // odometry that says 5 m (6σu more). Odometry and echoes cannot both hold: a result,
        // with a warning that the estimate is unreliable.
        let echoes: Vec<Vec<f64>> = x.iter().map(|&p| lateral_with_detours(p, 13.0, 1.5)).collect();
        let wrong: Vec<f64> = u.iter().map(|v| v + 3.0).collect();
        let e = run(&Input::without_amplitudes(echoes, wrong, 0.02, 0.5, x[0], None, 40.0));
        assert_eq!(e.x.len(), x.len());
        assert!(
            e.warnings.iter().any(|w| matches!(w, Warning::OdometryDisagrees { .. } | Warning::Unexplained { .. })),
            "{:?} {:?}",
            e.warnings,
            e.x
        );
    }
}
