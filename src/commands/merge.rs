//! `echopipe merge`: combines the output folders of the shards of one `bench` or `sweep` run
//! into exactly what the unsharded run writes (`evaluation::shard::check_merge`).

use evaluation::bench::{BenchRow, TimingRow, sort_rows, sort_timing};
use evaluation::shard::{MANIFEST, RunManifest, check_merge, claim_output};
use evaluation::sweep::{SweepRow, default_trials};
use evaluation::table::from_csv;
use std::path::{Path, PathBuf};

/// Arguments of `echopipe merge`.
#[derive(clap::Args)]
pub struct Args {
    /// The shards' output folders (one run's shards 1..N, in any order).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output folder of the merged run.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace the results of an earlier run in the output folder.
    #[arg(long)]
    pub force: bool,
}

fn read(dir: &Path, file: &str) -> anyhow::Result<String> {
    let p = dir.join(file);
    std::fs::read_to_string(&p).map_err(|e| anyhow::anyhow!("{}: {e} (is the shard complete?)", p.display()))
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let shards: Vec<(String, RunManifest)> = a
        .dirs
        .iter()
        .map(|d| Ok((d.display().to_string(), RunManifest::read(d).map_err(anyhow::Error::msg)?)))
        .collect::<anyhow::Result<_>>()?;
    let merged = check_merge(&shards).map_err(anyhow::Error::msg)?;
    match merged.command.as_str() {
        "bench" => {
            claim_output(&a.out, a.force, &super::bench::OUTPUTS).map_err(anyhow::Error::msg)?;
            let (mut rows, mut timing) = (Vec::<BenchRow>::new(), Vec::<TimingRow>::new());
            for d in &a.dirs {
                let name = d.join("bench.csv").display().to_string();
                rows.extend(from_csv::<BenchRow>(&read(d, "bench.csv")?, &name).map_err(anyhow::Error::msg)?);
                let name = d.join("timing.csv").display().to_string();
                timing.extend(from_csv::<TimingRow>(&read(d, "timing.csv")?, &name).map_err(anyhow::Error::msg)?);
                copy_folder(&d.join("layouts"), &a.out.join("layouts"))?;
                copy_folder(&d.join("surveys"), &a.out.join("surveys"))?;
            }
            sort_rows(&mut rows);
            sort_timing(&mut timing);
            super::bench::write_outputs(&a.out, &merged, &rows, &timing)?;
            crate::say!("merged {} shards: {} rows → {}/bench.csv, summary.md, bench.svg/.png", a.dirs.len(), rows.len(), a.out.display());
        }
        "sweep" => {
            claim_output(&a.out, a.force, &super::sweep::OUTPUTS).map_err(anyhow::Error::msg)?;
            let figure = merged.settings.get("figure").and_then(|v| v.as_str()).unwrap_or_default().to_string();
            let settings = super::sweep::settings_of(&figure)?;
            let trials = merged.settings.get("trials").and_then(|v| v.as_u64()).unwrap_or_else(|| default_trials(&figure));
            let mut rows = Vec::<SweepRow>::new();
            for d in &a.dirs {
                let name = d.join("sweep.csv").display().to_string();
                rows.extend(from_csv::<SweepRow>(&read(d, "sweep.csv")?, &name).map_err(anyhow::Error::msg)?);
            }
            evaluation::sweep::sort_rows(&settings, &mut rows);
            super::sweep::write_outputs(&a.out, &merged, &settings, &rows, trials)?;
            crate::say!("merged {} shards: {} rows → {}/sweep.csv, summary.md, sweep.svg/.png", a.dirs.len(), rows.len(), a.out.display());
        }
        other => anyhow::bail!("{}: unknown command `{other}` in {MANIFEST}", a.dirs[0].display()),
    }
    Ok(())
}

/// Copies the files of `from` (if it exists) into `to`, recursively.
fn copy_folder(from: &Path, to: &Path) -> anyhow::Result<()> {
    if !from.is_dir() {
        return Ok(());
    }
    super::ensure_dir(to)?;
    for e in std::fs::read_dir(from).map_err(|e| anyhow::anyhow!("{}: {e}", from.display()))? {
        let e = e.map_err(|e| anyhow::anyhow!("{}: {e}", from.display()))?;
        let target = to.join(e.file_name());
        if e.path().is_dir() {
            copy_folder(&e.path(), &target)?;
        } else {
            std::fs::copy(e.path(), &target).map_err(|err| anyhow::anyhow!("{} → {}: {err}", e.path().display(), target.display()))?;
        }
    }
    Ok(())
}
