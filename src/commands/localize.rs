//! `echopipe localize`: the pose-graph algorithms on a survey folder.

use localize::dataset::echoes::Echoes;
use localize::dataset::folder::check_output_folder;
use localize::dataset::survey::Survey;
use localize::dataset::truth::Truth;
use localize::files::{csv_bytes, write_bytes_atomic, write_json_atomic};
use localize::slam::baselines::{DEFAULT_RECOGNITION_RANGE_M, LoopClosureTruth};
use localize::slam::map::{FeatureKind, MappedFeature};
use localize::slam::metrics::{Metrics, TrueMap, metrics};
use localize::slam::{Algorithm, Estimate, Input, Localizer, Priors, Settings};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `echopipe localize`.
#[derive(clap::Args)]
pub struct Args {
    /// Survey folder (survey.toml and recordings, or echoes).
    pub dir: PathBuf,
    /// echo-slam (joint echo SLAM), advanced (the paper's), simple, odometry, odometry-ends or
    /// loop-closure (needs truth.json).
    #[arg(long, default_value = "echo-slam")]
    pub algorithm: String,
    /// Echoes to use (default: DIR/echoes.json when it exists, from `echopipe detect` or the
    /// measurement model; otherwise detection runs on the recordings).
    #[arg(long, conflicts_with = "detect")]
    pub echoes: Option<PathBuf>,
    /// Run detection on the recordings even when DIR/echoes.json exists.
    #[arg(long)]
    pub detect: bool,
    /// Also use the known far end (survey.toml's end_position_m) as a prior, as the preprint
    /// does; by default only the start is known, as in the journal version.
    #[arg(long)]
    pub end_known: bool,
    /// Output folder (default DIR/localize_ALGORITHM, or DIR/localize_ALGORITHM_ends with
    /// --end-known).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into --out even when it holds a dataset.
    #[arg(long)]
    pub force: bool,
}

#[derive(Serialize)]
struct PoseOut<'a> {
    recording: &'a str,
    x_m: f64,
    sigma_m: f64,
    /// The probability that the pose lies more than 0.5 m from x_m.
    off_probability: f64,
    /// The true position, when truth.json is there.
    #[serde(skip_serializing_if = "Option::is_none")]
    true_x_m: Option<f64>,
    /// |x_m − true_x_m|.
    #[serde(skip_serializing_if = "Option::is_none")]
    error_m: Option<f64>,
}

#[derive(Serialize)]
struct MapOut<'a> {
    features: &'a [MappedFeature],
}

/// One row of `poses.csv`: result.json's poses, flat (empty truth fields without truth).
#[derive(Serialize)]
struct PoseRow<'a> {
    pose: usize,
    recording: &'a str,
    section: usize,
    x_m: f64,
    sigma_m: f64,
    off_probability: f64,
    true_x_m: Option<f64>,
    error_m: Option<f64>,
}

/// One row of `features.csv`: result.json's map, flat.
#[derive(Serialize)]
struct FeatureRow {
    kind: FeatureKind,
    x_m: f64,
    l_m: f64,
    sigma_x_m: Option<f64>,
    sigma_l_m: Option<f64>,
    probability: f64,
    matched: Option<bool>,
}

/// The `result.json` document.
#[derive(Serialize)]
struct ResultFile<'a> {
    /// The program and its version.
    tool: String,
    algorithm: &'a str,
    /// `start` (x₀ only) or `start_and_end`.
    priors: &'static str,
    /// Where the echoes came from: a file, or `detected` from the recordings.
    echoes: &'a str,
    /// Every localizer setting the run used.
    settings: &'a Settings,
    poses: Vec<PoseOut<'a>>,
    sections: Vec<Vec<usize>>,
    map: MapOut<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    metrics: Option<Metrics>,
    constraints_used: usize,
    constraints_rejected: usize,
    warnings: Vec<String>,
}

/// Everything a run produced, for the demo and the pictures.
pub struct Run {
    /// The survey manifest.
    pub survey: Survey,
    /// The estimate.
    pub estimate: Estimate,
    /// Dead reckoning from the start.
    pub dead_reckoning: Vec<f64>,
    /// Truth, if the folder has it.
    pub truth: Option<Truth>,
    /// Metrics against the truth.
    pub metrics: Option<Metrics>,
    /// Whether the far end was a prior.
    pub end_known: bool,
    /// The localizer's settings.
    pub settings: Settings,
}

/// Runs `algorithm` on a folder with the given echoes.
pub fn run_on(dir: &Path, echoes: &Echoes, algorithm: Algorithm, end_known: bool) -> anyhow::Result<Run> {
    let survey = Survey::from_file(&dir.join("survey.toml"))?;
    let priors = if end_known { Priors::StartAndEnd } else { Priors::Start };
    let input = Input::from_dataset(&survey, echoes, priors)?;
    let truth_file = dir.join("truth.json");
    let truth = truth_file.exists().then(|| Truth::from_file_for(&truth_file, &survey)).transpose()?;
    let lc = truth.as_ref().map(|t| LoopClosureTruth {
        positions_m: t.poses.iter().map(|p| p.x_m).collect(),
        features_m: t.map.positions_m.clone(),
        range_m: DEFAULT_RECOGNITION_RANGE_M,
    });
    let localizer = Localizer::default();
    let estimate = localizer.localize(&input, algorithm, lc.as_ref())?;
    let metrics = truth.as_ref().map(|t| metrics(&estimate.x, &t.poses.iter().map(|p| p.x_m).collect::<Vec<_>>()));
    Ok(Run { dead_reckoning: input.dead_reckoning(), survey, estimate, truth, metrics, end_known, settings: *localizer.settings() })
}

/// Writes result.json and the pictures of a run into `out`; `echo_source` says where its
/// echoes came from.
pub fn write_run(run: &Run, out: &Path, echo_source: &str) -> anyhow::Result<()> {
    super::ensure_dir(out)?;
    let mut features = run.estimate.features.clone();
    if let Some(t) = &run.truth {
        let map = TrueMap::of(t);
        for f in &mut features {
            f.matched = Some(map.explains((f.x_m, f.l_m)));
        }
    }
    let truth_at = |t: usize| run.truth.as_ref().and_then(|tr| tr.poses.get(t)).map(|p| p.x_m);
    let doc = ResultFile {
        tool: format!("echopipe {}", env!("CARGO_PKG_VERSION")),
        algorithm: run.estimate.algorithm.name(),
        priors: if run.end_known { "start_and_end" } else { "start" },
        echoes: echo_source,
        settings: &run.settings,
        poses: run
            .survey
            .recordings
            .iter()
            .zip(run.estimate.x.iter().zip(&run.estimate.sigma).zip(&run.estimate.off_probability))
            .enumerate()
            .map(|(t, (r, ((&x, &s), &p)))| PoseOut {
                recording: &r.file,
                x_m: x,
                sigma_m: s,
                off_probability: p,
                true_x_m: truth_at(t),
                error_m: truth_at(t).map(|tx| (x - tx).abs()),
            })
            .collect(),
        sections: run.estimate.sections.iter().map(|r| r.clone().collect()).collect(),
        map: MapOut { features: &features },
        metrics: run.metrics,
        constraints_used: run.estimate.constraints.used,
        constraints_rejected: run.estimate.constraints.rejected,
        warnings: run.estimate.warnings.iter().map(|w| w.to_string()).collect(),
    };
    let section_of = |t: usize| run.estimate.sections.iter().position(|r| r.contains(&t)).unwrap_or(0);
    let poses = doc.poses.iter().enumerate().map(|(t, p)| PoseRow {
        pose: t,
        recording: p.recording,
        section: section_of(t),
        x_m: p.x_m,
        sigma_m: p.sigma_m,
        off_probability: p.off_probability,
        true_x_m: p.true_x_m,
        error_m: p.error_m,
    });
    let poses_csv = out.join("poses.csv");
    write_bytes_atomic(
        &poses_csv,
        &csv_bytes(&poses_csv, &["pose", "recording", "section", "x_m", "sigma_m", "off_probability", "true_x_m", "error_m"], poses)?,
    )?;
    let rows = features.iter().map(|f| FeatureRow {
        kind: f.kind,
        x_m: f.x_m,
        l_m: f.l_m,
        sigma_x_m: f.sigma_x_m,
        sigma_l_m: f.sigma_l_m,
        probability: f.probability,
        matched: f.matched,
    });
    let features_csv = out.join("features.csv");
    let columns = ["kind", "x_m", "l_m", "sigma_x_m", "sigma_l_m", "probability", "matched"];
    write_bytes_atomic(&features_csv, &csv_bytes(&features_csv, &columns, rows)?)?;
    write_json_atomic(&out.join("result.json"), &doc)?;
    let truth_x: Option<Vec<f64>> = run.truth.as_ref().map(|t| t.poses.iter().map(|p| p.x_m).collect());
    for ext in ["svg", "png"] {
        let route_m = run.survey.route_length_m;
        crate::plot::trajectory::draw(
            &run.estimate,
            &run.dead_reckoning,
            truth_x.as_deref(),
            route_m,
            &out.join(format!("trajectory.{ext}")),
        )?;
    }
    if run.estimate.maps() {
        let truth_map = run.truth.as_ref().map(|t| (t.map.positions_m.clone(), t.map.lateral_lengths_m.clone()));
        for ext in ["svg", "png"] {
            crate::plot::trajectory::draw_map(run.estimate.map.as_ref(), &features, truth_map.as_ref(), &out.join(format!("map.{ext}")))?;
        }
    }
    Ok(())
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let algorithm = Algorithm::from_name(&a.algorithm).ok_or_else(|| {
        anyhow::anyhow!("unknown algorithm `{}`; the algorithms are: {}", a.algorithm, Algorithm::ALL.map(|x| x.name()).join(", "))
    })?;
    let suffix = if a.end_known { "_ends" } else { "" };
    let out = a.out.clone().unwrap_or_else(|| a.dir.join(format!("localize_{}{suffix}", algorithm.name())));
    check_output_folder(&out, a.force)?;
    let in_dir = a.dir.join("echoes.json");
    let (echoes, source): (Echoes, String) = match &a.echoes {
        Some(p) => (Echoes::from_file(p)?, p.display().to_string()),
        None if in_dir.is_file() && !a.detect => {
            eprintln!("echoes from {} (--detect runs detection on the recordings instead)", in_dir.display());
            (Echoes::from_file(&in_dir)?, in_dir.display().to_string())
        }
        None => (super::detect::run_front_end(&a.dir, localize::sensing::FrontEndSettings::default().threshold)?.0, "detected".to_string()),
    };
    let run = run_on(&a.dir, &echoes, algorithm, a.end_known)?;
    for w in &run.estimate.warnings {
        eprintln!("warning: {w}");
    }
    write_run(&run, &out, &source)?;
    crate::say!(
        "{}: {} poses, {} sections, {} mapped features",
        algorithm.name(),
        run.estimate.x.len(),
        run.estimate.sections.len(),
        run.estimate.features.len()
    );
    crate::say!(
        "expected error rate {:.3} (the mean over the poses of each one's chance to lie more than 0.5 m off)",
        run.estimate.expected_error_rate()
    );
    if let Some(m) = run.metrics {
        crate::say!(
            "error rate {:.3}, median error {:.3} m, mean {:.3} m, max {:.3} m",
            m.error_rate,
            m.median_error_m,
            m.mean_error_m,
            m.max_error_m
        );
    }
    crate::say!(
        "wrote {}/result.json, poses.csv, features.csv, trajectory.svg/.png{}",
        out.display(),
        if run.estimate.maps() { ", map.svg/.png" } else { "" }
    );
    Ok(())
}
