//! `echopipe detect` and `echopipe plot-ir`: the sensing front-end on a survey folder.

use crate::plot::ir::{StackRow, draw_stack};
use localize::dataset::echoes::Echoes;
use localize::dataset::folder::check_output_file;
use localize::dataset::survey::Survey;
use localize::dataset::truth::Truth;
use localize::scoring::{Score, ScoreSettings, score_dataset};
use localize::sensing::{FrontEndSettings, Processed, detect, load_survey};
use std::path::{Path, PathBuf};

/// Arguments of `echopipe detect`.
#[derive(clap::Args)]
pub struct Args {
    /// Survey folder (survey.toml, chirp and recordings).
    pub dir: PathBuf,
    /// Where to write echoes.json (default DIR/echoes.json).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Score the detections against DIR/truth.json and print precision and recall.
    #[arg(long)]
    pub score: bool,
    /// Peak threshold relative to the strongest peak (default: the front end's, 0.02).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Write --out even over a file of a dataset (its manifest, recordings or truth).
    #[arg(long)]
    pub force: bool,
}

/// Arguments of `echopipe plot-ir`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// Survey folder.
    pub dir: PathBuf,
    /// Output file stem (default DIR/ir_stack): writes .svg and .png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the pictures even over files of a dataset.
    #[arg(long)]
    pub force: bool,
}

/// Runs the front-end, returning echoes and the processed recordings.
pub fn run_front_end(dir: &Path, threshold: f64) -> anyhow::Result<(Echoes, Vec<Processed>)> {
    let settings = FrontEndSettings { threshold, ..FrontEndSettings::default() }.check()?;
    let loaded = load_survey(dir)?;
    let (echoes, processed) = detect(&loaded, settings)?;
    for w in processed.iter().flat_map(|p| &p.warnings) {
        eprintln!("warning: {w}");
    }
    Ok((echoes, processed))
}

/// Precision and recall of `echoes` against DIR/truth.json.
pub fn score_against_truth(dir: &Path, echoes: &Echoes) -> anyhow::Result<Score> {
    let survey = Survey::from_file(&dir.join("survey.toml"))?;
    let truth = Truth::from_file_for(&dir.join("truth.json"), &survey)?;
    Ok(score_dataset(&truth, echoes, ScoreSettings::default(), &FrontEndSettings::default())?)
}

/// Runs `echopipe detect`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.dir.join("echoes.json"));
    check_output_file(&out, a.force)?;
    check_output_file(&out.with_extension("csv"), a.force)?;
    let (echoes, _) = run_front_end(&a.dir, a.threshold.unwrap_or(FrontEndSettings::default().threshold))?;
    super::ensure_parent(&out)?;
    echoes.write(&out)?;
    let n: usize = echoes.recordings.iter().map(|r| r.distances_m.len()).sum();
    crate::say!("{} echoes in {} recordings → {} (and .csv)", n, echoes.recordings.len(), out.display());
    if a.score {
        let s = score_against_truth(&a.dir, &echoes)?;
        crate::say!(
            "precision {:.3} ({} of {} detections), recall {:.3} ({} of {} first/second-order echoes)",
            s.precision(),
            s.true_positives,
            s.true_positives + s.false_positives,
            s.recall(),
            s.recalled,
            s.expected
        );
    }
    Ok(())
}

/// Draws the envelope stack of a survey, offset by position (true if truth.json is there,
/// else dead reckoning from the known start).
pub fn draw_survey_stack(dir: &Path, processed: &[Processed], out_stem: &Path) -> anyhow::Result<()> {
    let loaded = Survey::from_file(&dir.join("survey.toml"))?;
    let positions: Vec<f64> = match Truth::from_file_for(&dir.join("truth.json"), &loaded) {
        Ok(t) => t.poses.iter().map(|p| p.x_m).collect(),
        Err(_) => {
            let mut x = loaded.start_position_m;
            loaded
                .recordings
                .iter()
                .map(|r| {
                    x += r.odometry_m;
                    x
                })
                .collect()
        }
    };
    let rows: Vec<StackRow> = processed
        .iter()
        .zip(&positions)
        .map(|(p, &x)| StackRow { position_m: x, envelope: &p.envelope, detections: &p.echoes.distances_m })
        .collect();
    let max = loaded.route_length_m + 2.0;
    for ext in ["svg", "png"] {
        draw_stack(&rows, loaded.sample_rate_hz, loaded.speed_of_sound_mps, max, &out_stem.with_extension(ext))?;
    }
    Ok(())
}

/// Runs `echopipe plot-ir`.
pub fn run_plot(a: PlotArgs) -> anyhow::Result<()> {
    let stem = a.out.clone().unwrap_or_else(|| a.dir.join("ir_stack"));
    for ext in ["svg", "png"] {
        check_output_file(&stem.with_extension(ext), a.force)?;
    }
    let (_, processed) = run_front_end(&a.dir, FrontEndSettings::default().threshold)?;
    super::ensure_parent(&stem)?;
    draw_survey_stack(&a.dir, &processed, &stem)?;
    crate::say!("drew {}.svg and .png", stem.display());
    Ok(())
}
