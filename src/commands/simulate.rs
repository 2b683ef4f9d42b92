//! `echopipe simulate`: a virtual robot survey written as a dataset.

use crate::progress;
use localize::files::SampleFormat;
use sim::robot::dataset::{WriteOptions, write_dataset, write_measurements};
use sim::robot::measurements::{MeasurementSettings, simulate};
use sim::robot::settings::{Labels, SurveySettings};
use std::path::PathBuf;

/// Arguments of `echopipe simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Layout file (TOML); its [survey] table gives the defaults.
    pub network: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Survey settings file (a [survey] table) overriding the layout's.
    #[arg(long)]
    pub survey: Option<PathBuf>,
    /// Seed of every random draw.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Background-noise SNR in dB.
    #[arg(long, allow_hyphen_values = true)]
    pub snr_db: Option<f64>,
    /// Odometry noise σu per step in m.
    #[arg(long, allow_hyphen_values = true)]
    pub sigma_u: Option<f64>,
    /// Also write the clean impulse responses ir_NNNN.wav.
    #[arg(long)]
    pub write_ir: bool,
    /// Overwrite a dataset already in the folder.
    #[arg(long)]
    pub force: bool,
    /// Skip acoustics: write echoes.json from the measurement model (paper Section IV-D).
    #[arg(long)]
    pub measurements_only: bool,
    /// Measurement level: echo-distance noise σz in m (default: the survey's sigma_z_m, as σu
    /// is the survey's sigma_u_m).
    #[arg(long)]
    pub sigma_z: Option<f64>,
    /// Measurement level: most false positives per pose, θfp (default 8, the paper's).
    #[arg(long)]
    pub theta_fp: Option<u32>,
    /// Measurement level: most false negatives per pose, θfn (default 2, the paper's).
    #[arg(long)]
    pub theta_fn: Option<u32>,
    /// Most recordings the survey may make (default: the layout's [limits] max_recordings,
    /// else 20000).
    #[arg(long)]
    pub max_recordings: Option<u64>,
    /// How much labelling to write: `compact` (truth.json with the arrivals that matter) or
    /// `full` (also arrivals.csv with every arrival). Overrides the survey's `labels`.
    #[arg(long, value_enum)]
    pub labels: Option<LabelsArg>,
    /// Refuse before writing anything if the label files would exceed this many bytes.
    #[arg(long)]
    pub max_label_bytes: Option<u64>,
    /// How recordings and the chirp are stored. Overrides the survey's `sample_format`.
    #[arg(long, value_enum)]
    pub sample_format: Option<SampleFormatArg>,
    /// Measurement level: drop static (second-order) echoes.
    #[arg(long)]
    pub no_static: bool,
    #[command(flatten)]
    pub acoustics: super::AcousticsArgs,
}

/// The choices of `--sample-format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SampleFormatArg {
    /// 32-bit IEEE float, plain float header (exact).
    F32,
    /// 16-bit PCM, what Python's `wave` module and most recorders read.
    Pcm16,
    /// 24-bit PCM.
    Pcm24,
}

/// The choices of `--labels`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LabelsArg {
    /// truth.json with the arrivals that matter.
    Compact,
    /// Also arrivals.csv with every arrival.
    Full,
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let super::Scenario { network: mut net, synthesis: layout_synthesis, survey: layout_survey } = super::load_scenario(&a.network)?;
    if let Some(n) = a.max_recordings {
        anyhow::ensure!(n >= 1, "--max-recordings must be at least 1");
        net.limits.max_recordings = n;
    }
    let route = net.default_route()?;
    // Errors name the file the settings came from: the survey file, else the layout.
    let (mut s, source) = match &a.survey {
        Some(p) => (SurveySettings::from_file(p)?, p.display().to_string()),
        None => (layout_survey, net.source.clone()),
    };
    if let Some(v) = a.seed {
        s.seed = v;
    }
    if let Some(v) = a.snr_db {
        s.snr_db = v;
    }
    if let Some(v) = a.sigma_u {
        s.sigma_u_m = v;
    }
    if let Some(l) = a.labels {
        s.labels = match l {
            LabelsArg::Compact => Labels::Compact,
            LabelsArg::Full => Labels::Full,
        };
    }
    if let Some(v) = a.max_label_bytes {
        s.max_label_bytes = Some(v);
    }
    if let Some(f) = a.sample_format {
        s.sample_format = match f {
            SampleFormatArg::F32 => SampleFormat::F32,
            SampleFormatArg::Pcm16 => SampleFormat::Pcm16,
            SampleFormatArg::Pcm24 => SampleFormat::Pcm24,
        };
    }
    let s = s.check(route.length_m, &source, &net.limits)?;
    if a.measurements_only {
        let map = route.map(&net);
        // Every default from the library's: σz and σu from the survey, θ from the model's.
        let model = MeasurementSettings::default();
        let (sigma_z, theta_fp, theta_fn) =
            (a.sigma_z.unwrap_or(s.sigma_z_m), a.theta_fp.unwrap_or(model.theta_fp), a.theta_fn.unwrap_or(model.theta_fn));
        let ms = MeasurementSettings {
            sigma_z_m: sigma_z,
            sigma_u_m: s.sigma_u_m,
            theta_fp,
            theta_fn,
            with_static: !a.no_static,
            step_m: s.step_m,
            step_jitter_m: s.step_jitter_m,
            start_offset_m: s.start_offset_m,
            end_offset_m: s.end_offset_m,
            ..MeasurementSettings::default()
        };
        anyhow::ensure!(sigma_z.is_finite() && sigma_z > 0.0, "--sigma-z must be a positive number of m, got {sigma_z}");
        anyhow::ensure!(
            theta_fp <= net.limits.max_false_echoes,
            "--theta-fp {theta_fp} false echoes per pose is more than the limit of {} (raise it with [limits] max_false_echoes in the layout)",
            net.limits.max_false_echoes
        );
        let ms = ms.check(route.length_m, &net.limits)?;
        let run = simulate(&map.pipe_map(), &ms, s.seed, 0);
        write_measurements(&run, route.length_m, net.medium.speed_of_sound_mps, &ms, s.seed, &a.out, a.force)?;
        crate::say!("{} poses of echo sets written to {}/echoes.json (seed {})", run.echoes.len(), a.out.display(), s.seed);
        return Ok(());
    }
    let mut synthesis = layout_synthesis.into_inner();
    a.acoustics.apply(&mut synthesis)?;
    let synthesis = synthesis.check(&net.source)?;
    let n_est = ((route.length_m - s.start_offset_m - s.end_offset_m) / s.step_m).ceil() as u64 + 1;
    let pb = progress::bar(n_est, "simulating");
    let summary = write_dataset(&net, route, synthesis, &s, &a.out, WriteOptions { write_ir: a.write_ir, force: a.force }, &|_| pb.inc(1))?;
    pb.finish_and_clear();
    crate::say!(
        "{} recordings written to {} (seed {}, mean SNR {:.1} dB, recorder gain {:.3})",
        summary.recordings,
        a.out.display(),
        s.seed,
        summary.mean_snr_db,
        summary.recorder_gain
    );
    Ok(())
}
