//! `echopipe bench`: the end-to-end benchmark (`evaluation::bench`) — simulate, detect and
//! localize with every algorithm over layouts × seeds × settings, and write the tables,
//! summary and box plots.

use super::generate::GeneratorArgs;
use evaluation::bench::{BenchLayout, BenchRow, BenchSettings, LayoutSource, TimingRow, algorithm_order, blocks, family_order, summary};
use evaluation::shard::{MANIFEST, RunManifest, Shard, claim_output};
use evaluation::table::{from_csv, to_csv};
use localize::files::write_bytes_atomic;
use localize::slam::{Algorithm, Priors};
use sim::robot::dataset::{WriteOptions, prepare_output};
use std::path::{Path, PathBuf};

/// Which priors to localize with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PriorsArg {
    /// Only the start position (the journal version).
    X0,
    /// The start and the end positions (the preprint).
    Ends,
    /// Both of the above, each its own rows.
    Both,
}

/// Arguments of `echopipe bench`.
#[derive(clap::Args)]
pub struct Args {
    /// Layout files (or use --family and --layouts to generate them).
    pub layouts: Vec<PathBuf>,
    /// Generate this many layouts of --family (seeded by --layout-seed) instead of reading files.
    #[arg(long = "layouts", conflicts_with = "layouts")]
    pub count: Option<usize>,
    /// Seed of the layout generator.
    #[arg(long, default_value_t = 1)]
    pub layout_seed: u64,
    /// Surveys per layout and setting.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// Seed of the first survey: layout i's k-th survey has seed FIRST + i·SEEDS + k.
    #[arg(long, default_value_t = 1)]
    pub first_seed: u64,
    /// Odometry noise σu per step, m (several values: one setting each).
    #[arg(long = "sigma-u", num_args = 1.., value_delimiter = ',', default_values_t = [0.5])]
    pub sigma_u: Vec<f64>,
    /// Background-noise SNR, dB (several values: one setting each; default: each layout's).
    #[arg(long = "snr-db", num_args = 1.., value_delimiter = ',', allow_hyphen_values = true)]
    pub snr_db: Vec<f64>,
    /// Localize with only the start known (x0), both ends known (ends), or each (both).
    #[arg(long, value_enum, default_value = "both")]
    pub priors: PriorsArg,
    /// Output folder.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Also write every survey as a dataset (WAVs, survey.toml, truth.json) under OUT/surveys/.
    #[arg(long)]
    pub keep_wavs: bool,
    /// Run only shard K of N of the surveys (K from 1); `echopipe merge` combines the shards.
    #[arg(long, value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Replace the results of an earlier run in the output folder.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub acoustics: super::AcousticsArgs,
    #[command(flatten)]
    pub generator: GeneratorArgs,
}

/// Files a benchmark writes (besides run.json, layouts/ and surveys/).
pub const OUTPUTS: [&str; 5] = ["bench.csv", "timing.csv", "summary.md", "bench.svg", "bench.png"];

/// Writes a run's outputs: bench.csv and timing.csv, then summary.md and the box plots made
/// from bench.csv as parsed back (so a merged run writes the same bytes), then run.json.
pub fn write_outputs(dir: &Path, manifest: &RunManifest, rows: &[BenchRow], timing: &[TimingRow]) -> anyhow::Result<String> {
    let text = to_csv(rows).map_err(anyhow::Error::msg)?;
    write_bytes_atomic(&dir.join("bench.csv"), text.as_bytes())?;
    write_bytes_atomic(&dir.join("timing.csv"), to_csv(timing).map_err(anyhow::Error::msg)?.as_bytes())?;
    let rows: Vec<BenchRow> = from_csv(&text, "bench.csv").map_err(anyhow::Error::msg)?;
    let header = format!(
        "Settings: {}.\n\nError rate: share of poses off by more than 0.5 m. *Expected*: the error rate the estimates claim, the mean of each pose's probability to lie more than 0.5 m off (an honest claim equals the mean error rate). *Worse than odometry*: share of surveys whose error rate exceeds dead reckoning's (odometry-ends with both ends known), and in brackets how many of them carry no warning. *Within kσ*: share of poses whose error is within k times the reported σ (an honest σ gives 0.68 and 0.95). Feature recall and phantoms follow the matching rule of `localize::slam::metrics::map_score`; lateral recall is the same rule over the true laterals of 1 m or more whose far end the front end detected (`localize::slam::metrics::lateral_recall`).",
        serde_json::Value::Object(manifest.settings.clone())
    );
    let sum = summary(&rows, &header);
    write_bytes_atomic(&dir.join("summary.md"), sum.as_bytes())?;
    let families = family_order(&rows);
    let algorithms = algorithm_order(&rows);
    let panels: Vec<crate::plot::boxes::Panel> = blocks(&rows)
        .iter()
        .map(|b| crate::plot::boxes::Panel {
            title: b.title(),
            groups: families
                .iter()
                .map(|f| {
                    let per = algorithms
                        .iter()
                        .map(|a| {
                            rows.iter()
                                .filter(|r| &r.family == f && &r.algorithm == a && r.priors == b.priors && r.sigma_u_m == b.sigma_u_m)
                                .filter(|r| b.snr_db.is_none() || r.snr_db == b.snr_db)
                                .filter_map(|r| r.error_rate)
                                .collect()
                        })
                        .collect();
                    (f.clone(), per)
                })
                .collect(),
        })
        .collect();
    for ext in ["svg", "png"] {
        crate::plot::boxes::draw(&panels, &algorithms, "layout family", "error rate", &dir.join(format!("bench.{ext}")))?;
    }
    write_bytes_atomic(&dir.join(MANIFEST), serde_json::to_string_pretty(manifest)?.as_bytes())?;
    Ok(sum)
}

fn survey_dir(out: &Path, row: &BenchRow) -> PathBuf {
    let snr = row.snr_db.map(|v| format!("-snr{v}")).unwrap_or_default();
    out.join("surveys").join(format!("{}-seed{}-su{}{snr}", row.layout, row.seed, row.sigma_u_m))
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let layouts = match a.count {
        Some(count) => LayoutSource::Generated { generator: a.generator.checked()?, count, seed: a.layout_seed },
        None => LayoutSource::Files(a.layouts.clone()),
    };
    let mut method = None;
    let mut ratio = None;
    if a.acoustics.method.is_some() || a.acoustics.sensor_radius_ratio.is_some() {
        let mut s = sim::acoustics::settings::SynthesisSettings::default();
        a.acoustics.apply(&mut s)?;
        method = a.acoustics.method.map(|_| s.method);
        ratio = a.acoustics.sensor_radius_ratio.map(|_| s.sensor_radius_ratio);
    }
    let bench = BenchSettings {
        layouts,
        seeds: a.seeds,
        first_seed: a.first_seed,
        sigma_u_m: a.sigma_u.clone(),
        snr_db: if a.snr_db.is_empty() { vec![None] } else { a.snr_db.iter().map(|&v| Some(v)).collect() },
        method,
        sensor_radius_ratio: ratio,
        priors: match a.priors {
            PriorsArg::X0 => vec![Priors::Start],
            PriorsArg::Ends => vec![Priors::StartAndEnd],
            PriorsArg::Both => Priors::ALL.to_vec(),
        },
        algorithms: Algorithm::ALL.to_vec(),
    }
    .check()
    .map_err(anyhow::Error::msg)?;
    let shard = a.shard.unwrap_or(Shard::WHOLE);
    claim_output(&a.out, a.force, &OUTPUTS).map_err(anyhow::Error::msg)?;
    let started = std::time::Instant::now();
    let layouts: Vec<BenchLayout> = bench.layouts();
    for l in &layouts {
        if let Err(e) = &l.scenario {
            eprintln!("warning: layout {} does not load; its rows carry the error: {e}", l.name);
        }
        if let Some(text) = &l.text {
            super::ensure_dir(&a.out.join("layouts"))?;
            write_bytes_atomic(&a.out.join("layouts").join(format!("{}.toml", l.name)), text.as_bytes())?;
        }
    }
    let jobs = bench.jobs(layouts.len());
    let mine = jobs.iter().filter(|j| shard.owns(j.index)).count();
    let pb = crate::progress::bar(mine as u64, "surveys");
    let outputs = bench.run(&layouts, shard, a.keep_wavs, &|_| pb.inc(1));
    pb.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    if a.keep_wavs {
        for o in &outputs {
            if let (Some(survey), Some(first)) = (&o.survey, o.rows.first()) {
                let dir = survey_dir(&a.out, first);
                survey.write_claimed(prepare_output(&dir, a.force)?, WriteOptions::default())?;
            }
        }
    }
    let rows: Vec<BenchRow> = outputs.iter().flat_map(|o| o.rows.iter().cloned()).collect();
    let timing: Vec<TimingRow> = outputs.iter().flat_map(|o| o.timing.iter().cloned()).collect();
    let manifest = RunManifest::new("bench", bench.manifest_settings(), jobs.len(), shard);
    let text = write_outputs(&a.out, &manifest, &rows, &timing)?;
    crate::say!("{text}");
    let per_job = |f: fn(&TimingRow) -> f64| -> f64 {
        let mut seen = std::collections::BTreeMap::new();
        for t in &timing {
            seen.insert(t.job, f(t));
        }
        seen.values().sum()
    };
    let localize_s: f64 = timing.iter().map(|t| t.localize_s).sum();
    let of = if shard == Shard::WHOLE { String::new() } else { format!(" (shard {}/{})", shard.k, shard.n) };
    crate::say!(
        "{mine} surveys{of} in {wall:.1} s wall; CPU time spent simulating {:.1} s, detecting {:.1} s, localizing {localize_s:.1} s",
        per_job(|t| t.simulate_s),
        per_job(|t| t.detect_s),
    );
    let failed = rows.iter().filter(|r| !r.error.is_empty()).count();
    if failed > 0 {
        crate::say!("{failed} row(s) failed; see the Failures section of summary.md");
    }
    crate::say!("wrote {}/bench.csv, timing.csv, summary.md, bench.svg/.png, {MANIFEST}", a.out.display());
    Ok(())
}
