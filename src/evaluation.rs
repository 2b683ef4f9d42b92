//! The paper's evaluation (Section IV-D to IV-F) on the measurement-level simulator: settings
//! of Figures 7 and 8 and of the journal's Table II, one trial = one simulated trajectory
//! localized by one algorithm.

use localize::measurement_model::PipeMap;
use localize::slam::baselines::{DEFAULT_RECOGNITION_RANGE_M, LoopClosureTruth};
use localize::slam::metrics::{Metrics, metrics};
use localize::slam::{Algorithm, Input, Settings, localize};
use sim::robot::measurements::{MeasurementSettings, simulate};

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

/// One row of results.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Index of the setting.
    pub setting: usize,
    /// Algorithm.
    pub algorithm: Algorithm,
    /// Trial index.
    pub trial: u64,
    /// Metrics.
    pub metrics: Metrics,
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
                    vec![Algorithm::Simple, Algorithm::Advanced, Algorithm::Odometry],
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
                    vec![Algorithm::Simple, Algorithm::Advanced, Algorithm::Odometry],
                )
            })
            .collect(),
        _ => return None,
    })
}

/// Every figure id.
pub const FIGURES: [&str; 9] = ["7a", "7b", "7c", "7d", "8a", "8b", "8c", "8d", "table2"];

/// Runs `trial` of `setting` with every algorithm of the setting on `map`.
pub fn run_trial(setting_index: usize, setting: &Setting, map: &PipeMap, route_length_m: f64, seed: u64, trial: u64) -> Vec<Row> {
    let run = simulate(map, route_length_m, &setting.measurement, seed, trial);
    let truth = &run.trajectory.positions_m;
    let input = Input {
        echoes: run.echoes.clone(),
        odometry: run.trajectory.odometry_m.clone(),
        sigma_z_m: setting.measurement.sigma_z_m,
        sigma_u_m: setting.measurement.sigma_u_m,
        start_m: truth[0],
        end_m: setting.end_known.then(|| truth[truth.len() - 1]),
        range_m: setting.measurement.max_range_m.unwrap_or(route_length_m),
    };
    let lc = LoopClosureTruth { positions_m: truth.clone(), features_m: run.map.positions_m.clone(), range_m: DEFAULT_RECOGNITION_RANGE_M };
    setting
        .algorithms
        .iter()
        .map(|&a| {
            let m = match localize(&input, a, &Settings::measurement_model(), Some(&lc)) {
                Ok(est) => metrics(&est.x, truth),
                Err(_) => metrics(&input.dead_reckoning(), truth),
            };
            Row { setting: setting_index, algorithm: a, trial, metrics: m }
        })
        .collect()
}
