//! The paper's evaluation (Sections IV-D to IV-F) on the measurement-level simulator: the
//! settings of Figures 7 and 8 and of the journal's Table II, one trial = one simulated
//! trajectory localized by each algorithm of its setting.
//!
//! A localizer that fails on a trial gives a row with its error and no metrics: it is counted
//! and reported, never replaced by another algorithm's result.

use crate::shard::Shard;
use crate::table::{cell, median};
use localize::measurement_model::PipeMap;
use localize::slam::baselines::{DEFAULT_RECOGNITION_RANGE_M, LoopClosureTruth};
use localize::slam::metrics::metrics;
use localize::slam::{Algorithm, Input, Localizer};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::limits::Limits;
use sim::robot::measurements::{CheckedMeasurements, MeasurementSettings, simulate};
use std::fmt::Write as _;

/// One setting of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// Figure id (7a … 8d, table2).
    pub figure: String,
    /// Case letter of Fig. 7 (a–d).
    pub case: char,
    /// Swept parameter name.
    pub parameter: &'static str,
    /// Its value.
    pub value: f64,
    /// Measurement simulator settings.
    pub measurement: MeasurementSettings,
    /// Whether the far end is known.
    pub end_known: bool,
    /// Algorithms to run.
    pub algorithms: Vec<Algorithm>,
}

/// One row of `sweep.csv`: one trial of one setting localized by one algorithm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Figure id.
    pub figure: String,
    /// Case letter of Fig. 7 (a–d; d for Fig. 8 and Table II).
    pub case: String,
    /// Algorithm name.
    pub algorithm: String,
    /// Swept parameter.
    pub parameter: String,
    /// Its value.
    pub value: f64,
    /// Trial index.
    pub trial: u64,
    /// Share of poses off by more than 0.5 m (empty when the localizer failed).
    pub error_rate: Option<f64>,
    /// Median |x̂ − x|, m.
    pub median_error_m: Option<f64>,
    /// Mean |x̂ − x|, m.
    pub mean_error_m: Option<f64>,
    /// Why the localizer failed; empty when it did not.
    pub error: String,
}

fn case_settings(case: char) -> (bool, bool) {
    // (with_static, with_laterals)
    match case {
        'a' => (false, false),
        'b' => (true, false),
        'c' => (false, true),
        _ => (true, true),
    }
}

/// Every figure id.
pub const FIGURES: [&str; 11] = ["7a", "7b", "7c", "7d", "8a", "8b", "8c", "8d", "table2", "noise1", "noise2"];

/// Trials per setting by default: 25 as in the paper's Fig. 8, 50 for Table II and its noise
/// sweeps as in the journal.
pub fn default_trials(figure: &str) -> u64 {
    if matches!(figure, "table2" | "noise1" | "noise2") { 50 } else { 25 }
}

/// The settings of a figure. Figures 7 and 8 follow the preprint (both ends known); table2 the
/// journal (only x₀ known).
pub fn figure_settings(figure: &str) -> Option<Vec<Setting>> {
    let sigma_u = [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0];
    let base = MeasurementSettings::default();
    let mk = |case: char, parameter: &'static str, value: f64, m: MeasurementSettings, end_known: bool, algorithms: Vec<Algorithm>| {
        Setting { figure: figure.to_string(), case, parameter, value, measurement: m, end_known, algorithms }
    };
    let fig7 = |case: char| {
        let (with_static, with_laterals) = case_settings(case);
        sigma_u
            .iter()
            .map(|&su| {
                mk(
                    case,
                    "sigma_u_m",
                    su,
                    MeasurementSettings {
                        sigma_z_m: 0.1,
                        sigma_u_m: su,
                        theta_fp: 1,
                        theta_fn: 1,
                        with_static,
                        with_laterals,
                        ..base.clone()
                    },
                    true,
                    vec![Algorithm::EchoSlam, Algorithm::Simple, Algorithm::Advanced, Algorithm::Odometry],
                )
            })
            .collect::<Vec<_>>()
    };
    let all = Algorithm::ALL.to_vec();
    Some(match figure {
        "7a" => fig7('a'),
        "7b" => fig7('b'),
        "7c" => fig7('c'),
        "7d" => fig7('d'),
        "8a" => [0u32, 2, 4, 8, 16, 32]
            .iter()
            .map(|&v| mk('d', "theta_fp", v as f64, MeasurementSettings { theta_fp: v, ..base.clone() }, true, all.clone()))
            .collect(),
        "8b" => [0u32, 1, 2, 4, 6, 8]
            .iter()
            .map(|&v| mk('d', "theta_fn", v as f64, MeasurementSettings { theta_fn: v, ..base.clone() }, true, all.clone()))
            .collect(),
        "8c" => [0.05, 0.1, 0.15, 0.25, 0.35, 0.5]
            .iter()
            .map(|&v| mk('d', "sigma_z_m", v, MeasurementSettings { sigma_z_m: v, ..base.clone() }, true, all.clone()))
            .collect(),
        "8d" => sigma_u
            .iter()
            .map(|&v| mk('d', "sigma_u_m", v, MeasurementSettings { sigma_u_m: v, ..base.clone() }, true, all.clone()))
            .collect(),
        "table2" => [0.5, 1.0, 1.5, 2.0]
            .iter()
            .map(|&v| {
                mk(
                    'd',
                    "sigma_u_m",
                    v,
                    MeasurementSettings { sigma_z_m: 0.06, sigma_u_m: v, theta_fp: 1, theta_fn: 1, ..base.clone() },
                    false,
                    vec![Algorithm::EchoSlam, Algorithm::Simple, Algorithm::Advanced, Algorithm::Odometry],
                )
            })
            .collect(),
        // Beyond the paper: the journal's protocol (Table II: case d, θfp = θfn = 1, x₀ only)
        // with the echo noise swept, at σu = 1.0 m (noise1) and 2.0 m (noise2).
        "noise1" | "noise2" => {
            let su = if figure == "noise1" { 1.0 } else { 2.0 };
            [0.06, 0.1, 0.15, 0.2, 0.25, 0.3]
                .iter()
                .map(|&v| {
                    mk(
                        'd',
                        "sigma_z_m",
                        v,
                        MeasurementSettings { sigma_z_m: v, sigma_u_m: su, theta_fp: 1, theta_fn: 1, ..base.clone() },
                        false,
                        vec![Algorithm::EchoSlam, Algorithm::Advanced, Algorithm::Odometry],
                    )
                })
                .collect()
        }
        _ => return None,
    })
}

/// Runs `trial` of `setting`, whose measurement settings `measurement` were checked for the
/// route `map` lies along, with every algorithm of the setting.
pub fn run_trial(setting: &Setting, measurement: &CheckedMeasurements, map: &PipeMap, seed: u64, trial: u64) -> Vec<SweepRow> {
    let route_length_m = measurement.route_length_m();
    let run = simulate(map, measurement, seed, trial);
    let truth = &run.trajectory.positions_m;
    let input = Input::without_amplitudes(
        run.echoes.clone(),
        run.trajectory.odometry_m.clone(),
        setting.measurement.sigma_z_m,
        setting.measurement.sigma_u_m,
        truth[0],
        setting.end_known.then(|| truth[truth.len() - 1]),
        setting.measurement.max_range_m.unwrap_or(route_length_m),
    );
    let localizer = Localizer::default();
    let lc = LoopClosureTruth { positions_m: truth.clone(), features_m: run.map.positions_m.clone(), range_m: DEFAULT_RECOGNITION_RANGE_M };
    setting
        .algorithms
        .iter()
        .map(|&a| {
            let mut row = SweepRow {
                figure: setting.figure.clone(),
                case: setting.case.to_string(),
                algorithm: a.name().into(),
                parameter: setting.parameter.into(),
                value: setting.value,
                trial,
                error_rate: None,
                median_error_m: None,
                mean_error_m: None,
                error: String::new(),
            };
            match localizer.localize(&input, a, Some(&lc)) {
                Ok(est) => {
                    let m = metrics(&est.x, truth);
                    (row.error_rate, row.median_error_m, row.mean_error_m) =
                        (Some(m.error_rate), Some(m.median_error_m), Some(m.mean_error_m));
                }
                Err(e) => row.error = e.to_string(),
            }
            row
        })
        .collect()
}

/// The jobs (setting index, trial) of a sweep, in order; job j is the j-th of this list.
pub fn jobs(settings: &[Setting], trials: u64) -> Vec<(usize, u64)> {
    (0..settings.len()).flat_map(|s| (0..trials).map(move |t| (s, t))).collect()
}

/// Runs this shard's trials in parallel; rows come back in (setting, trial, algorithm) order
/// whatever the thread count. Every setting's measurement settings are checked first, for a
/// route of `route_length_m` within `limits`; the first that fails is the error.
#[allow(clippy::too_many_arguments)]
pub fn run_sweep(
    settings: &[Setting],
    map: &PipeMap,
    route_length_m: f64,
    limits: &Limits,
    seed: u64,
    trials: u64,
    shard: Shard,
    progress: &(dyn Fn() + Sync),
) -> sim::Result<Vec<SweepRow>> {
    let checked: Vec<CheckedMeasurements> =
        settings.iter().map(|s| s.measurement.check(route_length_m, limits)).collect::<sim::Result<_>>()?;
    let mine: Vec<(usize, u64)> = jobs(settings, trials).into_iter().enumerate().filter(|(j, _)| shard.owns(*j)).map(|(_, x)| x).collect();
    Ok(mine
        .par_iter()
        .flat_map_iter(|&(s, t)| {
            let rows = run_trial(&settings[s], &checked[s], map, seed, t);
            progress();
            rows
        })
        .collect())
}

/// Sorts rows (for instance, those of several shards) into the order an unsharded run
/// writes: by setting, trial, then algorithm.
pub fn sort_rows(settings: &[Setting], rows: &mut [SweepRow]) {
    let setting_of = |r: &SweepRow| settings.iter().position(|s| s.value == r.value).unwrap_or(usize::MAX);
    let alg_of = |r: &SweepRow| Algorithm::ALL.iter().position(|a| a.name() == r.algorithm).unwrap_or(usize::MAX);
    let order_in_setting = |r: &SweepRow| {
        settings.get(setting_of(r)).and_then(|s| s.algorithms.iter().position(|a| a.name() == r.algorithm)).unwrap_or(alg_of(r))
    };
    rows.sort_by_key(|r| (setting_of(r), r.trial, order_in_setting(r)));
}

/// The algorithms of a sweep, in the order results are reported.
pub fn algorithms_of(settings: &[Setting]) -> Vec<Algorithm> {
    Algorithm::ALL.into_iter().filter(|a| settings.iter().any(|s| s.algorithms.contains(a))).collect()
}

/// Medians per setting and algorithm, as Markdown, with the count of failed trials if any.
pub fn summary(settings: &[Setting], rows: &[SweepRow], trials: u64) -> String {
    let algs = algorithms_of(settings);
    let mut out = format!(
        "# Sweep {} ({} trials per setting)\n\nMedian error rate / median of the per-trajectory median error (m).\n\n| {} |",
        settings[0].figure, trials, settings[0].parameter
    );
    for a in &algs {
        let _ = write!(out, " {} |", a.name());
    }
    out.push_str("\n|---|");
    out.push_str(&"---|".repeat(algs.len()));
    out.push('\n');
    let mut failures = 0;
    for s in settings {
        let _ = write!(out, "| {} |", s.value);
        for a in &algs {
            let sel: Vec<&SweepRow> = rows.iter().filter(|r| r.value == s.value && r.algorithm == a.name()).collect();
            if sel.is_empty() {
                out.push_str(" — |");
                continue;
            }
            failures += sel.iter().filter(|r| !r.error.is_empty()).count();
            let er: Vec<f64> = sel.iter().filter_map(|r| r.error_rate).collect();
            let me: Vec<f64> = sel.iter().filter_map(|r| r.median_error_m).collect();
            let _ = write!(out, " {} / {} |", cell(median(&er)), cell(median(&me)));
        }
        out.push('\n');
    }
    if failures > 0 {
        let _ = writeln!(out, "\n{failures} trial(s) failed (their rows in sweep.csv carry the error) and are left out of the medians.");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn long_map() -> PipeMap {
        PipeMap::new(vec![0.0, 11.0, 24.5, 38.0, 52.5, 64.0, 75.0], vec![0.0, 2.0, 3.5, 1.5, 5.0, 2.5, 0.0])
    }

    /// Three shards together are the whole sweep, row for row, once sorted.
    #[test]
    fn shards_of_a_sweep_sort_back_into_the_whole() {
        let settings = figure_settings("7a").unwrap()[..2].to_vec();
        let whole = run_sweep(&settings, &long_map(), 75.0, &Limits::default(), 3, 2, Shard::WHOLE, &|| {}).unwrap();
        let mut parts: Vec<SweepRow> = (1..=3)
            .flat_map(|k| run_sweep(&settings, &long_map(), 75.0, &Limits::default(), 3, 2, Shard { k, n: 3 }, &|| {}).unwrap())
            .collect();
        assert_ne!(parts, whole, "the shards' rows come in another order");
        sort_rows(&settings, &mut parts);
        assert_eq!(parts, whole);
    }

    /// A localizer failure is a row with the error, not a substitute result.
    #[test]
    fn failures_are_rows_with_their_error() {
        let mut s = figure_settings("8d").unwrap().remove(2);
        s.algorithms = vec![Algorithm::LoopClosure];
        let rows = run_trial(&s, &s.measurement.check(75.0, &Limits::default()).unwrap(), &long_map(), 1, 0);
        assert!(rows[0].error.is_empty(), "the sweep gives the loop closure its truth");
        let text = summary(&[s.clone()], &rows, 1);
        assert!(!text.contains("failed"));
        let failed = SweepRow { error: "boom".into(), error_rate: None, ..rows[0].clone() };
        assert!(summary(&[s], &[failed], 1).contains("1 trial(s) failed"));
    }
}
