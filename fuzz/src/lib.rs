//! # echopipe-fuzz
//!
//! A deterministic fuzzer of every input EchoPipe reads and of what follows the readers: the
//! layout loader (with routes, maps and an impulse response), survey settings (with the drive
//! and a recording), survey.toml, echoes.json (with the localizer), truth.json, WAV files
//! (with the front end), the measurement simulator and every localizer.
//!
//! Inputs are mutations of a committed seed corpus (`fuzz/corpus`, and the layouts in
//! `networks/`) or generated from the extremes of each field, drawn from one seeded
//! generator per target: a run is reproducible from its seed, and input `i` of a target is
//! the same whatever else ran. Each input runs under `catch_unwind`; a panic is a finding,
//! saved with its message. A refusal with an error is a correct outcome.
//!
//! Stable Rust only: generated inputs and `catch_unwind` rather than `cargo fuzz` (which needs
//! nightly and a C++ toolchain). An input that exhausts memory aborts the process rather than
//! unwinding; the limits of `sim::limits` and `localize` exist so that none can.
//!
//! Run `cargo run --release -p echopipe-fuzz -- --help`; `docs/fuzzing.md` says how to run a
//! long campaign.

pub mod mutate;
pub mod targets;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use targets::{Corpus, Outcome, Target};

/// An input that panicked or ran long.
#[derive(Debug, Clone)]
pub struct Finding {
    /// The target.
    pub target: Target,
    /// The input's index in the target's sequence.
    pub index: u64,
    /// The panic message, or how long it ran.
    pub message: String,
    /// Where the input was saved.
    pub saved: Option<PathBuf>,
}

/// Counts of one target's inputs.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Counts {
    /// Inputs tried.
    pub inputs: u64,
    /// Read and processed to the end.
    pub accepted: u64,
    /// Refused with an error.
    pub refused: u64,
    /// Panicked.
    pub panicked: u64,
    /// Ran longer than the slow threshold.
    pub slow: u64,
    /// Longest input, s.
    pub longest_s: u64,
}

/// The result of a run.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// Per target, in [`Target::ALL`] order.
    pub counts: Vec<(Target, Counts)>,
    /// Panics and slow inputs.
    pub findings: Vec<Finding>,
}

impl Report {
    /// Inputs tried in all.
    pub fn inputs(&self) -> u64 {
        self.counts.iter().map(|c| c.1.inputs).sum()
    }

    /// A table for people.
    pub fn table(&self) -> String {
        let mut s = String::from("| target | inputs | accepted | refused | panicked | slow |\n|---|---:|---:|---:|---:|---:|\n");
        for (t, c) in &self.counts {
            s += &format!("| {} | {} | {} | {} | {} | {} |\n", t.name(), c.inputs, c.accepted, c.refused, c.panicked, c.slow);
        }
        s
    }
}

/// How long to fuzz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// This many inputs per target.
    Inputs(u64),
    /// Until this much time has passed, shared equally by the targets.
    Time(Duration),
}

/// Settings of a run.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Seed of the input sequences.
    pub seed: u64,
    /// The targets.
    pub targets: Vec<Target>,
    /// How long.
    pub budget: Budget,
    /// An input running longer than this is a finding.
    pub slow: Duration,
    /// Where findings are saved (none: not saved).
    pub findings_dir: Option<PathBuf>,
    /// Print every input to stderr before it runs (to find one that aborts the process).
    pub trace: bool,
}

thread_local! {
    static LAST_PANIC: std::cell::RefCell<String> = const { std::cell::RefCell::new(String::new()) };
}

/// Runs the fuzzer over the corpus under `root` (the repository).
pub fn run(root: &Path, s: &Settings, progress: &dyn Fn(Target, u64)) -> Result<Report, String> {
    let corpus = Corpus::load(root)?;
    remove_stale_scratch();
    let scratch = std::env::temp_dir().join(format!("echopipe-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
    if let Some(d) = &s.findings_dir {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    // Panics are findings, reported by the runner: keep their message, not their backtrace.
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(|info| {
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        LAST_PANIC.with(|p| *p.borrow_mut() = format!("{msg}{at}"));
    }));
    let mut report = Report::default();
    let share = match s.budget {
        Budget::Time(t) => Some(t / s.targets.len().max(1) as u32),
        Budget::Inputs(_) => None,
    };
    for &target in &s.targets {
        // One stream per target, fixed by its place in Target::ALL: input i of a target is the
        // same whichever targets run.
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        rng.set_stream(Target::ALL.iter().position(|&t| t == target).unwrap_or(0) as u64 + 1);
        let started = Instant::now();
        let mut c = Counts::default();
        loop {
            let done = match (s.budget, share) {
                (Budget::Inputs(n), _) => c.inputs >= n,
                (_, Some(t)) => started.elapsed() >= t,
                _ => true,
            };
            if done {
                break;
            }
            let index = c.inputs;
            let case = targets::draw(target, &mut rng, &corpus, &scratch);
            let bytes = case.bytes;
            if s.trace {
                eprintln!("--- {} #{index}\n{}", target.name(), String::from_utf8_lossy(&bytes));
            }
            let t0 = Instant::now();
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(case.run));
            let took = t0.elapsed();
            c.inputs += 1;
            c.longest_s = c.longest_s.max(took.as_secs());
            let mut finding = |message: String| {
                let saved = s.findings_dir.as_ref().map(|d| d.join(format!("{}-{index}.{}", target.name(), target.extension())));
                if let Some(p) = &saved {
                    let _ = std::fs::write(p, &bytes);
                    let _ = std::fs::write(p.with_extension("message.txt"), &message);
                }
                report.findings.push(Finding { target, index, message, saved });
            };
            match outcome {
                Ok(Outcome::Accepted) => c.accepted += 1,
                Ok(Outcome::Refused(_)) => c.refused += 1,
                Err(_) => {
                    c.panicked += 1;
                    finding(LAST_PANIC.with(|p| p.borrow().clone()));
                }
            }
            if took > s.slow {
                c.slow += 1;
                finding(format!("ran {:.1} s", took.as_secs_f64()));
            }
            if c.inputs.is_multiple_of(64) {
                progress(target, c.inputs);
            }
        }
        report.counts.push((target, c));
    }
    std::panic::set_hook(previous);
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(report)
}

/// Removes the scratch folders of fuzzers that ended without cleaning up (an input that
/// aborted the process); only where `/proc` tells which processes are alive.
fn remove_stale_scratch() {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(std::env::temp_dir()) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(|n| n.strip_prefix("echopipe-fuzz-")).and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}
