//! The measurement-level simulator of the paper's Section IV-D: echo-distance sets straight
//! from the measurement model, without acoustics, for evaluating localizers over thousands of
//! trajectories.
//!
//! Per pose: the expected echoes of the map (first order, and static echoes unless switched
//! off), each with N(0, σz²) noise; then N_fn ~ U{0..θfn} of them removed (false negatives)
//! and N_fp ~ U{0..θfp} false positives added, uniform over the sensing range. The expected
//! precision and recall are the paper's eqs. 12–13.

use super::settings::SurveySettings;
use super::trajectory::{Trajectory, drive};
use crate::error::{ConfigError, Result};
use crate::limits::Limits;
use localize::measurement_model::PipeMap;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Settings of the measurement simulator (defaults: the paper's Fig. 8 defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementSettings {
    /// Echo-distance noise σz in m (default 0.1).
    pub sigma_z_m: f64,
    /// Odometry noise σu per step in m (default 0.5).
    pub sigma_u_m: f64,
    /// Most false positives per pose, θfp (default 8).
    pub theta_fp: u32,
    /// Most false negatives per pose, θfn (default 2).
    pub theta_fn: u32,
    /// Keep static (second-order) echoes (default true; cases b and d of Fig. 7).
    pub with_static: bool,
    /// Keep the map's laterals (default true; cases c and d). Without them the pipe has only
    /// its end manholes, so the robot passes no lateral (cases a and b).
    pub with_laterals: bool,
    /// Sensing range in m: echoes beyond are not seen, false positives fall in [0, range]
    /// (default: the route length).
    pub max_range_m: Option<f64>,
    /// Nominal step in m (default 2.5, the paper's evaluation).
    pub step_m: f64,
    /// Step jitter σ in m (default 0.25).
    pub step_jitter_m: f64,
    /// Start offset in m (default 0.5).
    pub start_offset_m: f64,
    /// End offset in m (default 0.5).
    pub end_offset_m: f64,
}

impl Default for MeasurementSettings {
    fn default() -> Self {
        Self {
            sigma_z_m: 0.1,
            sigma_u_m: 0.5,
            theta_fp: 8,
            theta_fn: 2,
            with_static: true,
            with_laterals: true,
            max_range_m: None,
            step_m: 2.5,
            step_jitter_m: 0.25,
            start_offset_m: 0.5,
            end_offset_m: 0.5,
        }
    }
}

impl MeasurementSettings {
    /// The drive of these settings, as survey settings (the acoustic fields at their defaults).
    fn drive_settings(&self, seed: u64) -> SurveySettings {
        SurveySettings {
            step_m: self.step_m,
            step_jitter_m: self.step_jitter_m,
            start_offset_m: self.start_offset_m,
            end_offset_m: self.end_offset_m,
            sigma_u_m: self.sigma_u_m,
            sigma_z_m: self.sigma_z_m,
            seed,
            ..SurveySettings::default()
        }
    }

    /// Checks the settings on a route of `route_length_m` against `limits` (what [`simulate`]
    /// needs of them); errors name the field.
    pub fn check(&self, route_length_m: f64, limits: &Limits) -> Result<CheckedMeasurements> {
        const WHAT: &str = "measurement settings";
        // σz = 0 is a noise-free echo set (the tests' oracle), which a survey, whose
        // localizer divides by σz, may not have: the drive is checked with σz aside.
        if !(self.sigma_z_m.is_finite() && self.sigma_z_m >= 0.0) {
            return Err(
                ConfigError::new(WHAT, "measurements", "sigma_z_m", format!("must be a number ≥ 0 of m, got {}", self.sigma_z_m)).into()
            );
        }
        SurveySettings { sigma_z_m: 1.0, ..self.drive_settings(0) }.check(route_length_m, WHAT, limits)?;
        if self.theta_fp > limits.max_false_echoes {
            return Err(crate::limits::exceeded(
                WHAT,
                "measurements",
                "theta_fp",
                format!("{} false echoes per pose", self.theta_fp),
                limits.max_false_echoes,
                "raise [limits] max_false_echoes in the layout",
            )
            .into());
        }
        if let Some(r) = self.max_range_m
            && !(r.is_finite() && r > 0.0 && r <= localize::limits::MAX_SPAN_M)
        {
            return Err(ConfigError::new(WHAT, "measurements", "max_range_m", format!("must be a positive number of m, got {r}")).into());
        }
        Ok(CheckedMeasurements { settings: self.clone(), route_length_m })
    }
}

/// Measurement settings that passed [`MeasurementSettings::check`] for a route of a given
/// length: what [`simulate`] takes. Read its fields through `Deref`.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedMeasurements {
    settings: MeasurementSettings,
    route_length_m: f64,
}

impl CheckedMeasurements {
    /// The length of the route the settings were checked for, m.
    pub fn route_length_m(&self) -> f64 {
        self.route_length_m
    }
}

impl std::ops::Deref for CheckedMeasurements {
    type Target = MeasurementSettings;
    fn deref(&self) -> &MeasurementSettings {
        &self.settings
    }
}

/// One simulated trajectory with its measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementRun {
    /// True positions and odometry.
    pub trajectory: Trajectory,
    /// Echo distance sets ξ_t, sorted.
    pub echoes: Vec<Vec<f64>>,
    /// Per pose and echo (in the order of `echoes`), the noise-free distance of the expected
    /// echo it is, `None` for a false positive: the true association, for oracles.
    pub sources: Vec<Vec<Option<f64>>>,
    /// Per pose: true echoes kept.
    pub true_positives: Vec<usize>,
    /// Per pose: false positives added.
    pub false_positives: Vec<usize>,
    /// Per pose: true echoes removed.
    pub false_negatives: Vec<usize>,
    /// The map used (laterals removed when `with_laterals` is false).
    pub map: PipeMap,
}

/// The map actually used for a setting: without laterals, only the route's two ends remain.
pub fn effective_map(map: &PipeMap, route_length_m: f64, with_laterals: bool) -> PipeMap {
    if with_laterals { map.clone() } else { PipeMap::new(vec![0.0, route_length_m], vec![0.0, 0.0]) }
}

/// Simulates trial `trial` of a setting checked for the route `map` lies along. Each trial has
/// its own random stream derived from (seed, trial), so results do not depend on thread count
/// or order.
pub fn simulate(map: &PipeMap, s: &CheckedMeasurements, seed: u64, trial: u64) -> MeasurementRun {
    let route_length_m = s.route_length_m();
    let map = effective_map(map, route_length_m, s.with_laterals);
    let drive_settings = s.drive_settings(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(trial));
    let trajectory = drive(&drive_settings, route_length_m);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(trial.wrapping_add(1 << 40));
    let range = s.max_range_m.unwrap_or(route_length_m);
    let noise = Normal::new(0.0, s.sigma_z_m).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("zero σ is valid"));
    let (mut echoes, mut sources, mut tp, mut fp, mut fneg) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &x in &trajectory.positions_m {
        // Each echo with the expected distance it came from (of the features within range:
        // the same echoes, at a cost that does not grow with the route's length).
        let mut z: Vec<(f64, Option<f64>)> = map
            .near(x, range)
            .expected(x, s.with_static)
            .into_iter()
            .filter(|&d| d > 0.0 && d <= range)
            .map(|d| ((d + noise.sample(&mut rng)).abs(), Some(d)))
            .collect();
        let n_fn = (rng.random_range(0..=s.theta_fn) as usize).min(z.len());
        for _ in 0..n_fn {
            let k = rng.random_range(0..z.len());
            z.swap_remove(k);
        }
        let kept = z.len();
        let n_fp = rng.random_range(0..=s.theta_fp) as usize;
        for _ in 0..n_fp {
            z.push((rng.random::<f64>() * range, None));
        }
        z.sort_by(|a, b| a.0.total_cmp(&b.0));
        echoes.push(z.iter().map(|e| e.0).collect());
        sources.push(z.into_iter().map(|e| e.1).collect());
        tp.push(kept);
        fp.push(n_fp);
        fneg.push(n_fn);
    }
    MeasurementRun { trajectory, echoes, sources, true_positives: tp, false_positives: fp, false_negatives: fneg, map }
}

/// Expected precision, eq. 12: N_tp / (N_tp + θfp/2).
pub fn expected_precision(n_tp: f64, theta_fp: u32) -> f64 {
    n_tp / (n_tp + theta_fp as f64 / 2.0)
}

/// Expected recall, eq. 13: (N_tp − θfn/2) / N_tp.
pub fn expected_recall(n_tp: f64, theta_fn: u32) -> f64 {
    (n_tp - theta_fn as f64 / 2.0) / n_tp
}

#[cfg(test)]
mod tests {
    use super::*;

    fn long_map() -> PipeMap {
        PipeMap::new(vec![0.0, 11.0, 24.5, 38.0, 52.5, 64.0, 75.0], vec![0.0, 2.0, 3.5, 1.5, 5.0, 2.5, 0.0])
    }

    #[test]
    fn counts_and_precision_follow_the_paper_equations() {
        let s = MeasurementSettings::default();
        let s_sigma = s.sigma_z_m;
        let (mut tp, mut fp, mut fneg, mut poses, mut expected_true) = (0usize, 0usize, 0usize, 0usize, 0usize);
        for trial in 0..400 {
            let run = simulate(&long_map(), &s.check(75.0, &Limits::default()).unwrap(), 11, trial);
            poses += run.echoes.len();
            tp += run.true_positives.iter().sum::<usize>();
            fp += run.false_positives.iter().sum::<usize>();
            fneg += run.false_negatives.iter().sum::<usize>();
            expected_true += run
                .trajectory
                .positions_m
                .iter()
                .map(|&x| run.map.expected(x, true).into_iter().filter(|&d| d > 0.0 && d <= 75.0).count())
                .sum::<usize>();
            for ((z, src), (&t, &f)) in run.echoes.iter().zip(&run.sources).zip(run.true_positives.iter().zip(&run.false_positives)) {
                assert_eq!(z.len(), t + f);
                // The kept true echoes carry their source, within the noise of it.
                assert_eq!(src.iter().flatten().count(), t);
                assert!(z.iter().zip(src).all(|(e, s)| s.is_none_or(|d| (e - d).abs() < 6.0 * s_sigma)));
            }
        }
        let p = poses as f64;
        assert!((fp as f64 / p - 4.0).abs() < 0.1, "mean FP {}", fp as f64 / p);
        assert!((fneg as f64 / p - 1.0).abs() < 0.05, "mean FN {}", fneg as f64 / p);
        assert_eq!(tp + fneg, expected_true);
        let n_tp = expected_true as f64 / p;
        let precision = tp as f64 / (tp + fp) as f64;
        // Eq. 12 with N_tp the mean number of true positives kept per pose.
        let eq12 = expected_precision(tp as f64 / p, s.theta_fp);
        assert!((precision - eq12).abs() < 0.01, "{precision} vs {eq12}");
        let recall = tp as f64 / expected_true as f64;
        assert!((recall - expected_recall(n_tp, s.theta_fn)).abs() < 0.01, "{recall}");
    }

    #[test]
    fn noise_free_sets_are_the_measurement_model() {
        let s = MeasurementSettings { sigma_z_m: 0.0, theta_fp: 0, theta_fn: 0, ..MeasurementSettings::default() };
        let run = simulate(&long_map(), &s.check(75.0, &Limits::default()).unwrap(), 3, 0);
        for (x, z) in run.trajectory.positions_m.iter().zip(&run.echoes) {
            let mut e = long_map().expected(*x, true);
            e.sort_by(f64::total_cmp);
            assert_eq!(z, &e);
        }
        for (z, src) in run.echoes.iter().zip(&run.sources) {
            assert!(z.iter().zip(src).all(|(e, s)| *s == Some(*e)), "each noise-free echo is its source");
        }
        // Within a shorter range (the map cut to the features within it), every echo of the
        // whole map within the range, and no other.
        let short = MeasurementSettings { max_range_m: Some(20.0), ..s };
        let run = simulate(&long_map(), &short.check(75.0, &Limits::default()).unwrap(), 3, 0);
        for (x, z) in run.trajectory.positions_m.iter().zip(&run.echoes) {
            let mut e: Vec<f64> = long_map().expected(*x, true).into_iter().filter(|&d| d > 0.0 && d <= 20.0).collect();
            e.sort_by(f64::total_cmp);
            assert_eq!(z, &e);
        }
    }

    #[test]
    fn same_seed_same_run_and_cases_switch_sets() {
        let s = MeasurementSettings::default();
        assert_eq!(
            simulate(&long_map(), &s.check(75.0, &Limits::default()).unwrap(), 9, 4),
            simulate(&long_map(), &s.check(75.0, &Limits::default()).unwrap(), 9, 4)
        );
        assert_ne!(
            simulate(&long_map(), &s.check(75.0, &Limits::default()).unwrap(), 9, 4).echoes,
            simulate(&long_map(), &s.check(75.0, &Limits::default()).unwrap(), 9, 5).echoes
        );
        let a = MeasurementSettings { with_static: false, with_laterals: false, theta_fp: 0, theta_fn: 0, sigma_z_m: 0.0, ..s };
        let run = simulate(&long_map(), &a.check(75.0, &Limits::default()).unwrap(), 9, 0);
        for (x, z) in run.trajectory.positions_m.iter().zip(&run.echoes) {
            let mut e = vec![*x, 75.0 - x];
            e.sort_by(f64::total_cmp);
            assert_eq!(z, &e);
        }
    }
}
