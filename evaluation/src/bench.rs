//! The end-to-end benchmark: for every layout × seed × setting, simulate a survey with real
//! acoustics, detect echoes in its recordings with the sensing front end, and localize from
//! them with every algorithm — in memory, exactly as from the WAV files (the recordings are
//! rounded to 32-bit floats as the files hold them).
//!
//! A *job* is one survey: (layout, seed, σu, SNR). Jobs are numbered in that nesting order; a
//! job's rows are its algorithms × priors. Each row carries the paper's error rate and error
//! statistics, the share of poses within 1σ and 2σ of the reported σ (calibration), the map
//! scored against the truth ([`localize::slam::metrics::map_score`]), and the detection
//! precision and recall of the survey. A layout that fails to load and a localizer that fails
//! give rows with the error and no metrics; the run goes on.

use crate::shard::Shard;
use crate::table::{cell, mean, median};
use localize::dataset::truth::Truth;
use localize::scoring::{ScoreSettings, far_ends_heard, score_dataset};
use localize::sensing::{CheckedFrontEnd, detect};
use localize::slam::baselines::{DEFAULT_RECOGNITION_RANGE_M, LoopClosureTruth};
use localize::slam::metrics::{FAILED_SURVEY_ERROR_RATE, TrueMap, lateral_recall, map_score, metrics, within_sigmas};
use localize::slam::{Algorithm, Input, Localizer, Priors};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim::acoustics::settings::SynthesisMethod;
use sim::network::generate::{CheckedGenerator, Family};
use sim::robot::dataset::{SimulatedSurvey, simulate_survey};
use sim::scenario::Scenario;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Where the layouts come from.
#[derive(Debug, Clone, PartialEq)]
pub enum LayoutSource {
    /// Layout files, by path.
    Files(Vec<PathBuf>),
    /// `count` layouts drawn by the generator from `seed`.
    Generated {
        /// The generator's settings.
        generator: CheckedGenerator,
        /// How many layouts.
        count: usize,
        /// The generator's seed.
        seed: u64,
    },
}

/// Settings of a benchmark run.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchSettings {
    /// The layouts.
    pub layouts: LayoutSource,
    /// Surveys per layout and setting (default 10).
    pub seeds: u64,
    /// Seed of the first survey; the run's surveys use first_seed, first_seed + 1, … across its
    /// layouts (see [`CheckedBench::jobs`]; default 1).
    pub first_seed: u64,
    /// Odometry noise σu per step to run, m (default [0.5]).
    pub sigma_u_m: Vec<f64>,
    /// Background-noise SNRs to run, dB (default: each layout's own).
    pub snr_db: Vec<Option<f64>>,
    /// Impulse-response method (default: each layout's own).
    pub method: Option<SynthesisMethod>,
    /// Radial sensor position r/a (default: each layout's own).
    pub sensor_radius_ratio: Option<f64>,
    /// Priors to localize with (default both: x₀ only, and both ends).
    pub priors: Vec<Priors>,
    /// Algorithms (default all).
    pub algorithms: Vec<Algorithm>,
}

impl Default for BenchSettings {
    fn default() -> Self {
        Self {
            layouts: LayoutSource::Files(Vec::new()),
            seeds: 10,
            first_seed: 1,
            sigma_u_m: vec![0.5],
            snr_db: vec![None],
            method: None,
            sensor_radius_ratio: None,
            priors: Priors::ALL.to_vec(),
            algorithms: Algorithm::ALL.to_vec(),
        }
    }
}

/// Most surveys one run may simulate (all shards together). A benchmark beyond this would run
/// for days on a workstation; shard it over a cluster and raise the limit knowingly.
pub const MAX_JOBS: usize = 1_000_000;

/// Settings checked once ([`BenchSettings::check`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedBench(BenchSettings);

impl BenchSettings {
    /// Checks every setting; the message names it.
    pub fn check(self) -> Result<CheckedBench, String> {
        let n_layouts = match &self.layouts {
            LayoutSource::Files(f) => f.len(),
            LayoutSource::Generated { count, .. } => *count,
        };
        if n_layouts == 0 {
            return Err("no layouts: give layout files, or --family NAME --layouts N".into());
        }
        if self.seeds == 0 {
            return Err("--seeds must be at least 1".into());
        }
        if (self.first_seed as u128) + (self.seeds as u128) * (n_layouts as u128) > u64::MAX as u128 {
            return Err("--first-seed + --seeds overflows the seed range".into());
        }
        if let Some(v) = self.sigma_u_m.iter().find(|v| !(v.is_finite() && **v >= 0.0 && **v <= 100.0)) {
            return Err(format!("--sigma-u takes odometry noise in m, 0 to 100, got {v}"));
        }
        if let Some(v) = self.snr_db.iter().flatten().find(|v| !(v.is_finite() && v.abs() <= 200.0)) {
            return Err(format!("--snr-db takes a finite SNR in dB (−200 to 200), got {v}"));
        }
        if let Some(r) = self.sensor_radius_ratio
            && !(0.0..=1.0).contains(&r)
        {
            return Err(format!("--sensor-radius-ratio must lie in [0, 1] (0 on the axis, 1 at the wall), got {r}"));
        }
        for (name, empty) in [("--sigma-u", self.sigma_u_m.is_empty()), ("--snr-db", self.snr_db.is_empty())] {
            if empty {
                return Err(format!("{name}: give at least one value"));
            }
        }
        if self.priors.is_empty() || self.algorithms.is_empty() {
            return Err("at least one kind of priors and one algorithm are needed".into());
        }
        let jobs = (n_layouts as u128) * (self.seeds as u128) * (self.sigma_u_m.len() as u128) * (self.snr_db.len() as u128);
        if jobs > MAX_JOBS as u128 {
            return Err(format!(
                "{jobs} surveys (layouts × seeds × σu × SNR) is more than the limit of {MAX_JOBS}; run fewer, or shard the run"
            ));
        }
        Ok(CheckedBench(self))
    }
}

/// One layout of a run, loaded (or not).
#[derive(Debug, Clone)]
pub struct BenchLayout {
    /// The layout's name (its file stem, or the generated name).
    pub name: String,
    /// Its family: the generator's, or the file stem for a layout given by path (each given
    /// layout is its own family in the summary).
    pub family: String,
    /// The layout text (generated layouts only; written out for reproduction).
    pub text: Option<String>,
    /// The validated layout, or why it is not valid.
    pub scenario: Result<Scenario, String>,
}

/// One survey of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// Index in the whole run, from 0.
    pub index: usize,
    /// Index into the layouts.
    pub layout: usize,
    /// The survey's seed.
    pub seed: u64,
    /// Odometry noise σu, m.
    pub sigma_u_m: f64,
    /// SNR in dB, or the layout's own.
    pub snr_db: Option<f64>,
}

/// One row of `bench.csv`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BenchRow {
    /// Job index (survey) in the whole run.
    pub job: usize,
    /// Layout name.
    pub layout: String,
    /// Layout family (the file stem for a given layout).
    pub family: String,
    /// Survey seed.
    pub seed: u64,
    /// Odometry noise σu, m.
    pub sigma_u_m: f64,
    /// Background-noise SNR of the survey, dB (empty if the layout did not load).
    pub snr_db: Option<f64>,
    /// `x0` (start known) or `ends` (start and end known).
    pub priors: String,
    /// Algorithm name.
    pub algorithm: String,
    /// Poses in the survey.
    pub poses: Option<usize>,
    /// Share of poses off by more than 0.5 m.
    pub error_rate: Option<f64>,
    /// The error rate the estimate expects of itself: the mean over its poses of their
    /// probability to lie more than 0.5 m off (`localize::slam::Estimate::off_probability`).
    #[serde(default)]
    pub expected_error_rate: Option<f64>,
    /// Median |x̂ − x|, m.
    pub median_error_m: Option<f64>,
    /// Mean |x̂ − x|, m.
    pub mean_error_m: Option<f64>,
    /// Largest |x̂ − x|, m.
    pub max_error_m: Option<f64>,
    /// Share of poses with |x̂ − x| ≤ σ (0.68 for an honest σ).
    pub within_1sigma: Option<f64>,
    /// Share of poses with |x̂ − x| ≤ 2σ (0.95 for an honest σ).
    pub within_2sigma: Option<f64>,
    /// The dead-reckoning baseline's error rate on the same survey and priors (odometry for
    /// x₀ only, odometry-ends with both ends known), for the "worse than odometry" share.
    pub baseline_error_rate: Option<f64>,
    /// Share of the true map's features that the algorithm's map recalls (mapping algorithms).
    pub feature_recall: Option<f64>,
    /// Share of the true laterals of 1 m or more whose far end the front end detected that the
    /// algorithm's map recalls (`slam::metrics::lateral_recall`; mapping algorithms, and only
    /// when the survey has such a lateral).
    #[serde(default)]
    pub lateral_recall: Option<f64>,
    /// Mapped features that match no true one (mapping algorithms).
    pub phantoms: Option<usize>,
    /// Detection precision of the survey's echoes against the truth.
    pub detection_precision: Option<f64>,
    /// Detection recall of the survey's first- and second-order echoes.
    pub detection_recall: Option<f64>,
    /// Warnings the algorithm gave.
    pub warnings: usize,
    /// For an echo-slam survey with an error rate above 0.05: whether a trajectory following
    /// the truth is likelier under echo-slam's own model than its estimate (true: the search
    /// lost it; false: the model prefers the wrong one; empty when no lineage could follow the
    /// truth, see `localize::slam::echo_slam::check_against`).
    #[serde(default)]
    pub search_failure: Option<bool>,
    /// Why the row has no metrics (a layout that does not load, a failed simulation or
    /// localization); empty when it has them.
    pub error: String,
}

/// Wall times of one row, in `timing.csv` (kept out of `bench.csv`, which must be the same
/// bytes in every run, sharded or not).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingRow {
    /// Job index.
    pub job: usize,
    /// Priors name.
    pub priors: String,
    /// Algorithm name.
    pub algorithm: String,
    /// Simulating the survey (the job's, repeated on each of its rows), s.
    pub simulate_s: f64,
    /// Detecting its echoes (the job's), s.
    pub detect_s: f64,
    /// Localizing with this algorithm and priors, s.
    pub localize_s: f64,
}

/// What one job produced.
#[derive(Debug, Clone)]
pub struct JobOutput {
    /// Result rows, algorithms within priors.
    pub rows: Vec<BenchRow>,
    /// Wall times, the same order.
    pub timing: Vec<TimingRow>,
    /// The survey, when asked to keep it.
    pub survey: Option<SimulatedSurvey>,
}

impl CheckedBench {
    /// The settings.
    pub fn settings(&self) -> &BenchSettings {
        &self.0
    }

    /// Loads or generates the layouts (a layout that fails carries its error).
    pub fn layouts(&self) -> Vec<BenchLayout> {
        match &self.0.layouts {
            LayoutSource::Files(files) => files
                .iter()
                .map(|p| {
                    let name = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| p.display().to_string());
                    BenchLayout { family: name.clone(), name, text: None, scenario: Scenario::from_file(p).map_err(|e| e.to_string()) }
                })
                .collect(),
            LayoutSource::Generated { generator, count, seed } => (0..*count as u64)
                .into_par_iter()
                .map(|i| {
                    let g = generator.generate(*seed, i);
                    let name = g.layout.name.clone();
                    let scenario = Scenario::from_toml(&g.text, &format!("{name}.toml"), std::path::Path::new("."));
                    BenchLayout { name, family: g.family.name().into(), scenario: scenario.map_err(|e| e.to_string()), text: Some(g.text) }
                })
                .collect(),
        }
    }

    /// Every job of the whole run, in order. Survey seeds are numbered across the run —
    /// layout i's k-th survey has seed first_seed + i·seeds + k — so that no two layouts share
    /// their robot's drive and odometry noise (statistics over layouts would otherwise average
    /// over only `seeds` noise draws). The settings σu and SNR of one (layout, seed) share it:
    /// the same drive with noise of another size, which sharpens comparisons between settings.
    pub fn jobs(&self, n_layouts: usize) -> Vec<Job> {
        let s = &self.0;
        let mut out = Vec::new();
        for layout in 0..n_layouts {
            let first = s.first_seed + layout as u64 * s.seeds;
            for seed in first..first + s.seeds {
                for &sigma_u_m in &s.sigma_u_m {
                    for &snr_db in &s.snr_db {
                        out.push(Job { index: out.len(), layout, seed, sigma_u_m, snr_db });
                    }
                }
            }
        }
        out
    }

    /// The settings that shape the results, for the run manifest.
    pub fn manifest_settings(&self) -> serde_json::Map<String, serde_json::Value> {
        use serde_json::json;
        let s = &self.0;
        let mut m = serde_json::Map::new();
        match &s.layouts {
            LayoutSource::Files(f) => {
                m.insert("layouts".into(), json!(f.iter().map(|p| p.display().to_string()).collect::<Vec<_>>()));
            }
            LayoutSource::Generated { generator, count, seed } => {
                m.insert("family".into(), json!(generator.settings().family.name()));
                m.insert("generator".into(), json!(format!("{:?}", generator.settings())));
                m.insert("layouts".into(), json!(count));
                m.insert("layout_seed".into(), json!(seed));
            }
        }
        m.insert("seeds".into(), json!(s.seeds));
        m.insert("first_seed".into(), json!(s.first_seed));
        m.insert("sigma_u_m".into(), json!(s.sigma_u_m));
        m.insert("snr_db".into(), json!(s.snr_db));
        m.insert("method".into(), json!(s.method.map(|m| format!("{m:?}").to_lowercase())));
        m.insert("sensor_radius_ratio".into(), json!(s.sensor_radius_ratio));
        m.insert("priors".into(), json!(s.priors.iter().map(|p| p.name()).collect::<Vec<_>>()));
        m.insert("algorithms".into(), json!(s.algorithms.iter().map(|a| a.name()).collect::<Vec<_>>()));
        m
    }

    /// Runs one job; `keep` keeps the simulated survey for writing.
    pub fn run_job(&self, layout: &BenchLayout, job: &Job, keep: bool) -> JobOutput {
        let s = &self.0;
        let row = |priors: Priors, alg: Algorithm| BenchRow {
            job: job.index,
            layout: layout.name.clone(),
            family: layout.family.clone(),
            seed: job.seed,
            sigma_u_m: job.sigma_u_m,
            snr_db: job.snr_db,
            priors: priors.name().into(),
            algorithm: alg.name().into(),
            poses: None,
            error_rate: None,
            expected_error_rate: None,
            median_error_m: None,
            mean_error_m: None,
            max_error_m: None,
            within_1sigma: None,
            within_2sigma: None,
            baseline_error_rate: None,
            feature_recall: None,
            lateral_recall: None,
            phantoms: None,
            detection_precision: None,
            detection_recall: None,
            warnings: 0,
            search_failure: None,
            error: String::new(),
        };
        let failed = |e: String| {
            let rows: Vec<BenchRow> = s
                .priors
                .iter()
                .flat_map(|&p| s.algorithms.iter().map(move |&a| (p, a)))
                .map(|(p, a)| BenchRow { error: e.clone(), ..row(p, a) })
                .collect();
            let timing = rows.iter().map(TimingRow::zero).collect();
            JobOutput { rows, timing, survey: None }
        };
        let (net, base) = match &layout.scenario {
            Ok(sc) => (&sc.network, sc),
            Err(e) => return failed(e.clone()),
        };
        let started = Instant::now();
        let simulated = (|| -> Result<(SimulatedSurvey, f64), String> {
            let route = net.default_route().map_err(|e| e.to_string())?;
            let mut survey = base.survey.clone();
            survey.seed = job.seed;
            survey.sigma_u_m = job.sigma_u_m;
            if let Some(v) = job.snr_db {
                survey.snr_db = v;
            }
            let mut synthesis = base.synthesis.clone().into_inner();
            if let Some(m) = s.method {
                synthesis.method = m;
            }
            if let Some(r) = s.sensor_radius_ratio {
                synthesis.sensor_radius_ratio = r;
            }
            let synthesis = synthesis.check(&net.source).map_err(|e| e.to_string())?;
            let sim = simulate_survey(net, route, synthesis, &survey, &|_| {}).map_err(|e| e.to_string())?;
            Ok((sim, survey.snr_db))
        })();
        let (sim, snr_db) = match simulated {
            Ok(v) => v,
            Err(e) => return failed(e),
        };
        let simulate_s = started.elapsed().as_secs_f64();
        let started = Instant::now();
        let front = CheckedFrontEnd::default();
        let detected = detect(&sim.loaded(), front.clone()).map_err(|e| e.to_string());
        let detect_s = started.elapsed().as_secs_f64();
        let (echoes, _) = match detected {
            Ok(v) => v,
            Err(e) => return failed(e),
        };
        let score = score_dataset(&sim.truth, &echoes, ScoreSettings::default(), &front).ok();
        let far_ends = far_ends_heard(&sim.truth, &echoes, ScoreSettings::default());
        let truth_x: Vec<f64> = sim.truth.poses.iter().map(|p| p.x_m).collect();
        let lc = loop_closure_truth(&sim.truth);
        let localizer = Localizer::default();
        let mut rows = Vec::new();
        let mut timing = Vec::new();
        for &priors in &s.priors {
            let input = Input::from_dataset(&sim.manifest, &echoes, priors);
            let mut per_alg = Vec::new();
            for &alg in &s.algorithms {
                let mut r = BenchRow { snr_db: Some(snr_db), poses: Some(truth_x.len()), ..row(priors, alg) };
                if let Some(sc) = score {
                    (r.detection_precision, r.detection_recall) = (Some(sc.precision()), Some(sc.recall()));
                }
                let started = Instant::now();
                let est = input
                    .as_ref()
                    .map_err(|e| e.to_string())
                    .and_then(|i| localizer.localize_with_model(i, alg, Some(&lc)).map_err(|e| e.to_string()));
                let localize_s = started.elapsed().as_secs_f64();
                match est {
                    Ok((est, model)) => {
                        let m = metrics(&est.x, &truth_x);
                        r.error_rate = Some(m.error_rate);
                        r.expected_error_rate = Some(est.expected_error_rate());
                        r.median_error_m = Some(m.median_error_m);
                        r.mean_error_m = Some(m.mean_error_m);
                        r.max_error_m = Some(m.max_error_m);
                        r.within_1sigma = Some(within_sigmas(&est.x, &est.sigma, &truth_x, 1.0));
                        r.within_2sigma = Some(within_sigmas(&est.x, &est.sigma, &truth_x, 2.0));
                        if est.maps() {
                            let mapped: Vec<(f64, f64)> = est.features.iter().map(|f| (f.x_m, f.l_m)).collect();
                            let map = TrueMap::of(&sim.truth);
                            let ms = map_score(&mapped, &map);
                            (r.feature_recall, r.phantoms) = (Some(ms.recall()), Some(ms.phantoms));
                            r.lateral_recall = lateral_recall(&mapped, &map, &far_ends);
                        }
                        r.warnings = est.warnings.len();
                        if diagnosed(&r) {
                            r.search_failure = input
                                .as_ref()
                                .ok()
                                .zip(model.as_ref())
                                .and_then(|(i, m)| localizer.check_echo_slam(i, m, &truth_x).ok().flatten())
                                .and_then(|c| c.search_failed());
                        }
                    }
                    Err(e) => r.error = e,
                }
                timing.push(TimingRow {
                    job: job.index,
                    priors: r.priors.clone(),
                    algorithm: r.algorithm.clone(),
                    simulate_s,
                    detect_s,
                    localize_s,
                });
                per_alg.push(r);
            }
            let baseline = match priors {
                Priors::Start => Algorithm::Odometry,
                Priors::StartAndEnd => Algorithm::OdometryEnds,
            };
            let base = per_alg.iter().find(|r| r.algorithm == baseline.name()).and_then(|r| r.error_rate).or_else(|| {
                // The baseline is not among the algorithms run: compute it (it costs nothing).
                input.as_ref().ok().and_then(|i| localizer.localize(i, baseline, None).ok()).map(|e| metrics(&e.x, &truth_x).error_rate)
            });
            for r in &mut per_alg {
                r.baseline_error_rate = base;
            }
            rows.extend(per_alg);
        }
        JobOutput { rows, timing, survey: keep.then_some(sim) }
    }

    /// Runs the jobs of `shard` in parallel; outputs come back in job order whatever the
    /// thread count. `done()` is called as each job finishes.
    pub fn run(&self, layouts: &[BenchLayout], shard: Shard, keep: bool, done: &(dyn Fn(&JobOutput) + Sync)) -> Vec<JobOutput> {
        let mine: Vec<Job> = self.jobs(layouts.len()).into_iter().filter(|j| shard.owns(j.index)).collect();
        mine.par_iter()
            .map(|j| {
                let out = self.run_job(&layouts[j.layout], j, keep);
                done(&out);
                out
            })
            .collect()
    }
}

impl TimingRow {
    fn zero(r: &BenchRow) -> Self {
        Self { job: r.job, priors: r.priors.clone(), algorithm: r.algorithm.clone(), simulate_s: 0.0, detect_s: 0.0, localize_s: 0.0 }
    }
}

/// What the loop-closure baseline may know: the true positions and the map's features.
pub fn loop_closure_truth(truth: &Truth) -> LoopClosureTruth {
    LoopClosureTruth {
        positions_m: truth.poses.iter().map(|p| p.x_m).collect(),
        features_m: truth.map.positions_m.clone(),
        range_m: DEFAULT_RECOGNITION_RANGE_M,
    }
}

/// Sorts rows into the order an unsharded run writes: job, priors, algorithm.
pub fn sort_rows(rows: &mut [BenchRow]) {
    let p = |r: &BenchRow| Priors::ALL.iter().position(|p| p.name() == r.priors).unwrap_or(usize::MAX);
    let a = |r: &BenchRow| Algorithm::ALL.iter().position(|a| a.name() == r.algorithm).unwrap_or(usize::MAX);
    rows.sort_by_key(|r| (r.job, p(r), a(r)));
}

/// Sorts timing rows the same way.
pub fn sort_timing(rows: &mut [TimingRow]) {
    let p = |r: &TimingRow| Priors::ALL.iter().position(|p| p.name() == r.priors).unwrap_or(usize::MAX);
    let a = |r: &TimingRow| Algorithm::ALL.iter().position(|a| a.name() == r.algorithm).unwrap_or(usize::MAX);
    rows.sort_by_key(|r| (r.job, p(r), a(r)));
}

/// A group of rows the summary reports together: one kind of priors at one σu and SNR.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Priors name.
    pub priors: String,
    /// σu, m.
    pub sigma_u_m: f64,
    /// SNR, dB (None where the layouts' own values differ or are unknown).
    pub snr_db: Option<f64>,
}

impl Block {
    /// A title for the block.
    pub fn title(&self) -> String {
        let priors = if self.priors == "ends" { "both ends known" } else { "x₀ only" };
        let snr = self.snr_db.map(|v| format!(", SNR {v} dB")).unwrap_or_default();
        format!("{priors}, σu = {} m{snr}", self.sigma_u_m)
    }

    fn holds(&self, r: &BenchRow) -> bool {
        r.priors == self.priors && r.sigma_u_m == self.sigma_u_m && (self.snr_db.is_none() || r.snr_db == self.snr_db)
    }
}

/// The blocks of a table, in first-appearance order. Rows whose SNR is unknown (failed
/// layouts) fall into every block of their priors and σu.
pub fn blocks(rows: &[BenchRow]) -> Vec<Block> {
    let mut out: Vec<Block> = Vec::new();
    let snrs: Vec<f64> = {
        let mut v: Vec<f64> = rows.iter().filter_map(|r| r.snr_db).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let one_snr = snrs.len() <= 1;
    for r in rows {
        let b = Block { priors: r.priors.clone(), sigma_u_m: r.sigma_u_m, snr_db: if one_snr { None } else { r.snr_db } };
        if (r.snr_db.is_some() || one_snr) && !out.contains(&b) {
            out.push(b);
        }
    }
    out
}

/// Values of `f` in first-appearance order.
fn distinct(rows: &[BenchRow], f: impl Fn(&BenchRow) -> &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        if !out.iter().any(|v| v == f(r)) {
            out.push(f(r).to_string());
        }
    }
    out
}

/// Whether the row is an echo-slam survey that failed, whose cause the benchmark diagnoses
/// (`search_failure`).
fn diagnosed(r: &BenchRow) -> bool {
    r.algorithm == Algorithm::EchoSlam.name() && r.error_rate.is_some_and(|e| e > FAILED_SURVEY_ERROR_RATE)
}

/// Statistics of one family and algorithm in one block.
#[derive(Debug, Clone, PartialEq)]
pub struct CellStats {
    /// Surveys (rows).
    pub surveys: usize,
    /// Rows with an error.
    pub failures: usize,
    /// Mean, median and worst error rate over the rows that ran.
    pub error_rate: (Option<f64>, Option<f64>, Option<f64>),
    /// Mean expected error rate (what the estimates claim of themselves; an honest claim
    /// equals the mean error rate).
    pub expected_error_rate: Option<f64>,
    /// Share of surveys with an error rate above the dead-reckoning baseline's.
    pub worse_than_odometry: Option<f64>,
    /// How many of those carry no warning (the "never unflagged").
    pub worse_unflagged: usize,
    /// Mean shares of poses within 1σ and 2σ.
    pub within: (Option<f64>, Option<f64>),
    /// Mean feature recall, lateral recall and phantoms per survey.
    pub map: (Option<f64>, Option<f64>, Option<f64>),
    /// Median of the per-survey median error, m.
    pub median_error_m: Option<f64>,
}

/// The statistics of the rows `sel`.
pub fn cell_stats(sel: &[&BenchRow]) -> CellStats {
    let ok: Vec<&&BenchRow> = sel.iter().filter(|r| r.error.is_empty()).collect();
    let er: Vec<f64> = ok.iter().filter_map(|r| r.error_rate).collect();
    let is_worse = |r: &BenchRow| r.error_rate.zip(r.baseline_error_rate).map(|(e, b)| e > b + 1e-12);
    let worse: Vec<f64> = ok.iter().filter_map(|r| is_worse(r).map(|w| if w { 1.0 } else { 0.0 })).collect();
    let col = |f: fn(&BenchRow) -> Option<f64>| -> Vec<f64> { ok.iter().filter_map(|r| f(r)).collect() };
    CellStats {
        surveys: sel.len(),
        failures: sel.len() - ok.len(),
        error_rate: (mean(&er), median(&er), er.iter().copied().reduce(f64::max)),
        expected_error_rate: mean(&col(|r| r.expected_error_rate)),
        worse_than_odometry: mean(&worse),
        worse_unflagged: ok.iter().filter(|r| is_worse(r) == Some(true) && r.warnings == 0).count(),
        within: (mean(&col(|r| r.within_1sigma)), mean(&col(|r| r.within_2sigma))),
        map: (mean(&col(|r| r.feature_recall)), mean(&col(|r| r.lateral_recall)), mean(&col(|r| r.phantoms.map(|p| p as f64)))),
        median_error_m: median(&col(|r| r.median_error_m)),
    }
}

/// The Markdown summary of a run's rows: per block, a table of family × algorithm, then a
/// compact table of mean error rates; `header` describes the run.
pub fn summary(rows: &[BenchRow], header: &str) -> String {
    let families = distinct(rows, |r| &r.family);
    let algorithms = distinct(rows, |r| &r.algorithm);
    let n_layouts = distinct(rows, |r| &r.layout).len();
    let jobs = {
        let mut j: Vec<usize> = rows.iter().map(|r| r.job).collect();
        j.dedup();
        j.len()
    };
    let mut out = format!("# Benchmark end to end from WAVs\n\n{header}\n\n{jobs} surveys of {n_layouts} layouts.\n");
    for b in blocks(rows) {
        let in_block: Vec<&BenchRow> = rows.iter().filter(|r| b.holds(r)).collect();
        let _ = write!(
            out,
            "\n## {}\n\n| family | algorithm | surveys | failed | mean error rate | expected | median | worst | worse than odometry (unflagged) | median error (m) | within 1σ | within 2σ | feature recall | lateral recall | phantoms |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
            b.title()
        );
        for f in &families {
            for a in &algorithms {
                let sel: Vec<&BenchRow> = in_block.iter().copied().filter(|r| &r.family == f && &r.algorithm == a).collect();
                if sel.is_empty() {
                    continue;
                }
                let c = cell_stats(&sel);
                let _ = writeln!(
                    out,
                    "| {f} | {a} | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} | {} | {} | {} |",
                    c.surveys,
                    c.failures,
                    cell(c.error_rate.0),
                    cell(c.expected_error_rate),
                    cell(c.error_rate.1),
                    cell(c.error_rate.2),
                    cell(c.worse_than_odometry),
                    c.worse_unflagged,
                    cell(c.median_error_m),
                    cell(c.within.0),
                    cell(c.within.1),
                    cell(c.map.0),
                    cell(c.map.1),
                    cell(c.map.2),
                );
            }
        }
        let _ = write!(out, "\nMean error rate:\n\n| family |");
        for a in &algorithms {
            let _ = write!(out, " {a} |");
        }
        let _ = write!(out, "\n|---|{}\n", "---|".repeat(algorithms.len()));
        for f in &families {
            let _ = write!(out, "| {f} |");
            for a in &algorithms {
                let sel: Vec<&BenchRow> = in_block.iter().copied().filter(|r| &r.family == f && &r.algorithm == a).collect();
                let _ = write!(out, " {} |", cell(cell_stats(&sel).error_rate.0));
            }
            out.push('\n');
        }
        let failed_here: Vec<&BenchRow> = in_block.iter().copied().filter(|r| diagnosed(r)).collect();
        if !failed_here.is_empty() {
            let _ = write!(
                out,
                "\nEcho-slam surveys above error rate {FAILED_SURVEY_ERROR_RATE}, by cause (*search*: a trajectory following the truth is likelier under its model than its estimate; *model*: the estimate is likelier; *unresolved*: no lineage followed the truth):\n\n| family | surveys | search | model | unresolved |\n|---|---|---|---|---|\n"
            );
            for f in &families {
                let sel: Vec<&&BenchRow> = failed_here.iter().filter(|r| &r.family == f).collect();
                if !sel.is_empty() {
                    let count = |v: Option<bool>| sel.iter().filter(|r| r.search_failure == v).count();
                    let _ = writeln!(out, "| {f} | {} | {} | {} | {} |", sel.len(), count(Some(true)), count(Some(false)), count(None));
                }
            }
        }
    }
    let failed: Vec<&BenchRow> = rows.iter().filter(|r| !r.error.is_empty()).collect();
    if !failed.is_empty() {
        let _ = write!(out, "\n## Failures\n\n{} row(s) carry an error (left out of every statistic above):\n\n", failed.len());
        let mut seen: Vec<(String, String, String)> = Vec::new();
        for r in failed {
            let key = (r.layout.clone(), r.algorithm.clone(), r.error.clone());
            if !seen.contains(&key) {
                let _ = writeln!(out, "* {} / {}: {}", r.layout, r.algorithm, r.error.replace('\n', " "));
                seen.push(key);
            }
        }
    }
    out
}

/// Families in a stable order for pictures: the generator's, then any other.
pub fn family_order(rows: &[BenchRow]) -> Vec<String> {
    let mut fams = distinct(rows, |r| &r.family);
    let rank = |f: &str| Family::ALL.iter().position(|g| g.name() == f).unwrap_or(Family::ALL.len());
    fams.sort_by_key(|f| rank(f));
    fams
}

/// The algorithms in a run's rows, in first-appearance order.
pub fn algorithm_order(rows: &[BenchRow]) -> Vec<String> {
    distinct(rows, |r| &r.algorithm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::network::generate::GeneratorSettings;

    fn small(count: usize) -> CheckedBench {
        let generator = GeneratorSettings { main_length_m: sim::network::generate::Span::new(12.0, 16.0), ..GeneratorSettings::default() }
            .check()
            .unwrap();
        BenchSettings {
            layouts: LayoutSource::Generated { generator, count, seed: 5 },
            seeds: 1,
            algorithms: vec![Algorithm::EchoSlam, Algorithm::Odometry],
            ..BenchSettings::default()
        }
        .check()
        .unwrap()
    }

    /// A layout that fails to load gives rows with its error; the others run.
    #[test]
    fn a_bad_layout_is_a_row_with_its_error_and_the_run_goes_on() {
        let b = small(1);
        let mut layouts = b.layouts();
        layouts.push(BenchLayout { name: "broken".into(), family: "broken".into(), text: None, scenario: Err("broken.toml: bad".into()) });
        let out = b.run(&layouts, Shard::WHOLE, false, &|_| {});
        let rows: Vec<&BenchRow> = out.iter().flat_map(|o| &o.rows).collect();
        assert_eq!(rows.len(), 2 * 2 * 2);
        assert!(rows.iter().filter(|r| r.layout == "broken").all(|r| r.error.contains("bad") && r.error_rate.is_none()));
        assert!(rows.iter().filter(|r| r.layout != "broken").all(|r| r.error.is_empty() && r.error_rate.is_some()));
        // Odometry's rows hold their own error rate as the baseline with x₀ only.
        let odo = rows.iter().find(|r| r.algorithm == "odometry" && r.priors == "x0" && r.layout != "broken").unwrap();
        assert_eq!(odo.baseline_error_rate, odo.error_rate);
        let text = summary(&rows.into_iter().cloned().collect::<Vec<_>>(), "test");
        assert!(text.contains("## Failures") && text.contains("broken / echo-slam"), "{text}");
    }

    #[test]
    fn the_summary_counts_echo_slams_failures_by_cause() {
        let r = |error_rate: f64, search_failure: Option<bool>| BenchRow {
            family: "main".into(),
            priors: "x0".into(),
            sigma_u_m: 0.5,
            algorithm: Algorithm::EchoSlam.name().into(),
            error_rate: Some(error_rate),
            search_failure,
            ..BenchRow::default()
        };
        let rows = [r(0.2, Some(true)), r(0.3, Some(true)), r(0.1, Some(false)), r(0.5, None), r(0.0, None)];
        let text = summary(&rows, "test");
        assert!(text.contains("| main | 4 | 2 | 1 | 1 |"), "{text}");
        // A run where every survey passes has no such table.
        assert!(!summary(&rows[4..], "test").contains("by cause"));
    }

    #[test]
    fn surveys_worse_than_odometry_are_counted_with_those_that_carry_no_warning() {
        let r = |error_rate: f64, baseline: f64, warnings: usize| BenchRow {
            family: "main".into(),
            priors: "x0".into(),
            sigma_u_m: 0.5,
            algorithm: Algorithm::EchoSlam.name().into(),
            error_rate: Some(error_rate),
            baseline_error_rate: Some(baseline),
            warnings,
            ..BenchRow::default()
        };
        // Worse and warned, worse and silent, as good as odometry and silent, better.
        let rows = [r(0.6, 0.4, 2), r(0.5, 0.3, 0), r(0.3, 0.3, 0), r(0.0, 0.5, 1)];
        let c = cell_stats(&rows.iter().collect::<Vec<_>>());
        assert_eq!((c.worse_than_odometry, c.worse_unflagged), (Some(0.5), 1));
        assert!(summary(&rows, "test").contains("| 0.500 (1) |"), "{}", summary(&rows, "test"));
    }

    #[test]
    fn settings_are_checked_naming_the_option() {
        let base = || BenchSettings { layouts: LayoutSource::Files(vec!["a.toml".into()]), ..BenchSettings::default() };
        assert!(BenchSettings { seeds: 0, ..base() }.check().unwrap_err().contains("--seeds"));
        assert!(BenchSettings { sigma_u_m: vec![f64::NAN], ..base() }.check().unwrap_err().contains("--sigma-u"));
        assert!(BenchSettings { snr_db: vec![Some(1e300)], ..base() }.check().unwrap_err().contains("--snr-db"));
        assert!(BenchSettings { layouts: LayoutSource::Files(vec![]), ..base() }.check().unwrap_err().contains("no layouts"));
        let e = BenchSettings { seeds: 2_000_000, ..base() }.check().unwrap_err();
        assert!(e.contains("more than the limit"), "{e}");
    }
}
