//! `echopipe compare`: two `bench` runs of the same surveys compared survey by survey
//! (`evaluation::compare`): per block, the change of the mean error rate with a 95 % bootstrap
//! interval, and whether the interval resolves it.

use evaluation::bench::BenchRow;
use evaluation::compare::{compare, markdown};
use evaluation::table::from_csv;
use std::path::{Path, PathBuf};

/// Arguments of `echopipe compare`.
#[derive(clap::Args)]
pub struct Args {
    /// The baseline run: a `bench` output folder or its bench.csv.
    pub baseline: PathBuf,
    /// The candidate run, of the same layouts, seeds and settings.
    pub candidate: PathBuf,
    /// Bootstrap resamples per block (at most 1 000 000).
    #[arg(long, default_value_t = 10_000)]
    pub resamples: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Compare only this algorithm's rows (default: every algorithm in both runs).
    #[arg(long)]
    pub algorithm: Option<String>,
}

/// The rows of a run given as its folder or its bench.csv.
fn rows(path: &Path) -> anyhow::Result<(Vec<BenchRow>, String)> {
    let file = if path.is_dir() { path.join("bench.csv") } else { path.to_path_buf() };
    let name = file.display().to_string();
    let text =
        std::fs::read_to_string(&file).map_err(|e| anyhow::anyhow!("{name}: {e} (a bench output folder or its bench.csv expected)"))?;
    Ok((from_csv::<BenchRow>(&text, &name).map_err(anyhow::Error::msg)?, name))
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (mut base, base_name) = rows(&a.baseline)?;
    let (mut cand, cand_name) = rows(&a.candidate)?;
    if let Some(alg) = &a.algorithm {
        base.retain(|r| &r.algorithm == alg);
        cand.retain(|r| &r.algorithm == alg);
        if base.is_empty() {
            anyhow::bail!("--algorithm: {base_name} has no rows of `{alg}`");
        }
    }
    let (table, unpaired) = compare((&base, &base_name), (&cand, &cand_name), a.resamples, a.seed).map_err(anyhow::Error::msg)?;
    crate::say!("candidate {cand_name} against baseline {base_name}: mean error rate, survey by survey");
    crate::say!();
    crate::say!("{}", markdown(&table).trim_end());
    if unpaired > 0 {
        crate::say!();
        crate::say!("{unpaired} surveys have an error rate in only one of the two runs and are left out");
    }
    Ok(())
}
