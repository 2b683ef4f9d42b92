//! `echopipe-fuzz`: the deterministic fuzzer (see the library docs and docs/fuzzing.md).

use clap::Parser;
use fuzz::targets::Target;
use fuzz::{Budget, Settings};
use std::path::PathBuf;
use std::time::Duration;

/// Fuzz EchoPipe's readers, front end, simulators and localizers with inputs mutated from the
/// committed corpus; panics and slow inputs are saved as findings.
#[derive(Parser)]
#[command(name = "echopipe-fuzz", version, about)]
struct Args {
    /// Seed of the input sequences (a run is reproducible from it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Inputs per target (default 500, unless --minutes is given).
    #[arg(long, conflicts_with = "minutes")]
    inputs: Option<u64>,
    /// Fuzz for this long, shared equally by the targets.
    #[arg(long)]
    minutes: Option<f64>,
    /// Only these targets (default: all).
    #[arg(long, value_enum, num_args = 1.., value_delimiter = ',')]
    target: Vec<Target>,
    /// An input running longer than this many seconds is a finding.
    #[arg(long, default_value_t = 10.0)]
    slow_s: f64,
    /// Where findings are saved.
    #[arg(long, default_value = "target/fuzz-findings")]
    findings: PathBuf,
    /// Print every input to stderr before it runs (to find one that aborts the process).
    #[arg(long)]
    trace: bool,
    /// The repository (its fuzz/corpus and networks/).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/.."))]
    root: PathBuf,
}

fn main() -> std::process::ExitCode {
    let a = Args::parse();
    let budget = match a.minutes {
        Some(m) if m.is_finite() && m > 0.0 && m <= 7.0 * 24.0 * 60.0 => Budget::Time(Duration::from_secs_f64(m * 60.0)),
        Some(m) => {
            eprintln!("error: --minutes must lie in (0, 10080], got {m}");
            return std::process::ExitCode::FAILURE;
        }
        None => Budget::Inputs(a.inputs.unwrap_or(500)),
    };
    if !(a.slow_s.is_finite() && a.slow_s > 0.0) {
        eprintln!("error: --slow-s must be a positive number of seconds, got {}", a.slow_s);
        return std::process::ExitCode::FAILURE;
    }
    let s = Settings {
        seed: a.seed,
        targets: if a.target.is_empty() { Target::ALL.to_vec() } else { a.target.clone() },
        budget,
        slow: Duration::from_secs_f64(a.slow_s),
        findings_dir: Some(a.findings.clone()),
        trace: a.trace,
    };
    let report = match fuzz::run(&a.root, &s, &|t, n| eprint!("\r{}: {n} inputs   ", t.name())) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    eprintln!();
    println!("{}", report.table());
    println!("{} inputs, {} findings (seed {})", report.inputs(), report.findings.len(), a.seed);
    for f in &report.findings {
        println!(
            "  {} #{}: {} ({})",
            f.target.name(),
            f.index,
            f.message,
            f.saved.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
        );
    }
    if report.findings.is_empty() { std::process::ExitCode::SUCCESS } else { std::process::ExitCode::FAILURE }
}
