//! `echopipe sweep`: the paper's Figures 7 and 8 and the journal's Table II on the
//! measurement-level simulator (`evaluation::sweep`).

use evaluation::shard::{MANIFEST, RunManifest, Shard, claim_output};
use evaluation::sweep::{FIGURES, Setting, SweepRow, algorithms_of, default_trials, figure_settings, jobs, run_sweep, summary};
use evaluation::table::{from_csv, to_csv};
use localize::files::write_bytes_atomic;
use std::path::{Path, PathBuf};

/// Arguments of `echopipe sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// Figure: 7a, 7b, 7c, 7d, 8a, 8b, 8c, 8d or table2.
    #[arg(long)]
    pub figure: String,
    /// Trials per setting (default 25; 50 for table2).
    #[arg(long)]
    pub trials: Option<u64>,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Layout whose default route and map are simulated: a file, or a shipped layout by name.
    #[arg(long, default_value = "long_pipe")]
    pub network: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/sweep")]
    pub out: PathBuf,
    /// Run only shard K of N of the trials (K from 1); `echopipe merge` combines the shards.
    #[arg(long, value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Replace the results of an earlier run in the output folder.
    #[arg(long)]
    pub force: bool,
}

/// Files a sweep writes (besides run.json).
pub const OUTPUTS: [&str; 4] = ["sweep.csv", "summary.md", "sweep.svg", "sweep.png"];

/// The settings of a figure, or an error naming the figures.
pub fn settings_of(figure: &str) -> anyhow::Result<Vec<Setting>> {
    figure_settings(figure).ok_or_else(|| anyhow::anyhow!("unknown figure `{figure}`; the figures are: {}", FIGURES.join(", ")))
}

/// Writes a sweep's outputs from its rows: sweep.csv, then summary.md and the box plots made
/// from the table as parsed back (so that a merged run writes the same bytes), then run.json.
pub fn write_outputs(dir: &Path, manifest: &RunManifest, settings: &[Setting], rows: &[SweepRow], trials: u64) -> anyhow::Result<String> {
    let text = to_csv(rows).map_err(anyhow::Error::msg)?;
    write_bytes_atomic(&dir.join("sweep.csv"), text.as_bytes())?;
    let rows: Vec<SweepRow> = from_csv(&text, "sweep.csv").map_err(anyhow::Error::msg)?;
    let sum = summary(settings, &rows, trials);
    write_bytes_atomic(&dir.join("summary.md"), sum.as_bytes())?;
    let algs: Vec<String> = algorithms_of(settings).iter().map(|a| a.name().to_string()).collect();
    let panel = crate::plot::boxes::Panel {
        title: format!("Figure {}: error rate against {}", settings[0].figure, settings[0].parameter),
        groups: settings
            .iter()
            .map(|s| {
                let per: Vec<Vec<f64>> = algs
                    .iter()
                    .map(|a| rows.iter().filter(|r| r.value == s.value && &r.algorithm == a).filter_map(|r| r.error_rate).collect())
                    .collect();
                (format!("{}", s.value), per)
            })
            .collect(),
    };
    for ext in ["svg", "png"] {
        crate::plot::boxes::draw(
            std::slice::from_ref(&panel),
            &algs,
            settings[0].parameter,
            "error rate (share of poses off by > 0.5 m)",
            &dir.join(format!("sweep.{ext}")),
        )?;
    }
    let json = serde_json::to_string_pretty(manifest)?;
    write_bytes_atomic(&dir.join(MANIFEST), json.as_bytes())?;
    Ok(sum)
}

/// The manifest settings of a sweep.
pub fn manifest_settings(figure: &str, trials: u64, seed: u64, network: &Path) -> serde_json::Map<String, serde_json::Value> {
    let mut m = serde_json::Map::new();
    m.insert("figure".into(), figure.into());
    m.insert("trials".into(), trials.into());
    m.insert("seed".into(), seed.into());
    m.insert("network".into(), network.display().to_string().into());
    m
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let settings = settings_of(&a.figure)?;
    let trials = a.trials.unwrap_or_else(|| default_trials(&a.figure));
    anyhow::ensure!((1..=100_000).contains(&trials), "--trials must lie in 1..=100000, got {trials}");
    let shard = a.shard.unwrap_or(Shard::WHOLE);
    let sc = super::load_scenario(&a.network)?;
    let net = &sc.network;
    let route = net.default_route()?;
    let m = route.map(net);
    let map = m.pipe_map();
    claim_output(&a.out, a.force, &OUTPUTS).map_err(anyhow::Error::msg)?;
    let started = std::time::Instant::now();
    let total = jobs(&settings, trials).len();
    let mine = (0..total).filter(|&j| shard.owns(j)).count();
    let pb = crate::progress::bar(mine as u64, "trials");
    let rows = run_sweep(&settings, &map, route.length_m, &net.limits, a.seed, trials, shard, &|| pb.inc(1))?;
    pb.finish_and_clear();
    let manifest = RunManifest::new("sweep", manifest_settings(&a.figure, trials, a.seed, &a.network), total, shard);
    let text = write_outputs(&a.out, &manifest, &settings, &rows, trials)?;
    crate::say!("{text}");
    let of = if shard == Shard::WHOLE { String::new() } else { format!(" (shard {}/{})", shard.k, shard.n) };
    crate::say!(
        "{mine} trials{of} in {:.1} s; wrote {}/sweep.csv, summary.md, sweep.svg/.png, {MANIFEST}",
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}
