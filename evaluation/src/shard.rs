//! Shards: a deterministic share of a run's jobs, for users who outgrow one machine, and the
//! record each run leaves (`run.json`) so that shards can be merged and runs told apart.
//!
//! Shard K of N (K from 1) takes the jobs whose index j satisfies j mod N = K − 1: every job
//! belongs to exactly one shard, and shards of one run are about equally long whatever the
//! order of the jobs. A merge accepts shards only when they come from the same command, the
//! same settings and the same version, and together cover 1..N exactly once; then it sorts
//! their rows back into job order, so its tables are byte-identical to an unsharded run's.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// Shard K of N.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which share, from 1.
    pub k: usize,
    /// How many shares.
    pub n: usize,
}

impl Shard {
    /// The whole run.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Parses `K/N`; the message says what was expected.
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard takes K/N with 1 ≤ K ≤ N (shard K of N), got `{s}`");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if n == 0 {
            return Err(format!("--shard {s}: N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(format!("--shard {s}: K must lie in 1..={n}"));
        }
        Ok(Shard { k, n })
    }

    /// Whether job `j` (from 0) belongs to this shard.
    pub fn owns(&self, j: usize) -> bool {
        j % self.n == self.k - 1
    }
}

/// What one run did: written as `run.json` into its output folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunManifest {
    /// Always `echopipe`.
    pub tool: String,
    /// The version that ran.
    pub version: String,
    /// `bench` or `sweep`.
    pub command: String,
    /// Every setting that shapes the results, by name.
    pub settings: serde_json::Map<String, serde_json::Value>,
    /// Jobs in the whole run (all shards).
    pub jobs: usize,
    /// The share this run did; `None` for a whole or merged run.
    pub shard: Option<Shard>,
}

/// The manifest's file name.
pub const MANIFEST: &str = "run.json";

impl RunManifest {
    /// A manifest for `command` with `settings`.
    pub fn new(command: &str, settings: serde_json::Map<String, serde_json::Value>, jobs: usize, shard: Shard) -> Self {
        Self {
            tool: "echopipe".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            command: command.into(),
            settings,
            jobs,
            shard: (shard != Shard::WHOLE).then_some(shard),
        }
    }

    /// Reads `DIR/run.json`.
    pub fn read(dir: &Path) -> Result<Self, String> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e} (is this an echopipe output folder?)", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: not a run manifest: {e}", path.display()))
    }
}

/// Checks that `shards` (with the folder each came from) are the complete set of one run's
/// shards, and returns the manifest of the merged run. Errors name the folder and the field
/// that differs.
pub fn check_merge(shards: &[(String, RunManifest)]) -> Result<RunManifest, String> {
    let Some((first_dir, first)) = shards.first() else {
        return Err("merge needs at least one shard folder".into());
    };
    for (dir, m) in shards {
        let Some(shard) = m.shard else {
            return Err(format!("{dir}: holds a whole run, not a shard (run.json has no `shard`)"));
        };
        let differ = |field: &str, a: &dyn std::fmt::Display, b: &dyn std::fmt::Display| {
            format!("{dir} and {first_dir} come from different runs: `{field}` is {a} in one and {b} in the other")
        };
        if m.tool != first.tool {
            return Err(differ("tool", &m.tool, &first.tool));
        }
        if m.version != first.version {
            return Err(differ("version", &m.version, &first.version));
        }
        if m.command != first.command {
            return Err(differ("command", &m.command, &first.command));
        }
        for key in m.settings.keys().chain(first.settings.keys()) {
            let (a, b) = (m.settings.get(key), first.settings.get(key));
            if a != b {
                let show = |v: Option<&serde_json::Value>| v.map(|v| v.to_string()).unwrap_or_else(|| "absent".into());
                return Err(differ(&format!("settings.{key}"), &show(a), &show(b)));
            }
        }
        if m.jobs != first.jobs {
            return Err(differ("jobs", &m.jobs, &first.jobs));
        }
        let n = first.shard.map_or(0, |s| s.n);
        if shard.n != n {
            return Err(differ("shard.n", &shard.n, &n));
        }
    }
    let n = first.shard.map_or(0, |s| s.n);
    let mut seen = vec![None; n];
    for (dir, m) in shards {
        let k = m.shard.map_or(0, |s| s.k);
        if let Some(other) = &seen[k - 1] {
            return Err(format!("shard {k}/{n} is given twice: {other} and {dir}"));
        }
        seen[k - 1] = Some(dir.clone());
    }
    let missing: Vec<String> = seen.iter().enumerate().filter(|(_, d)| d.is_none()).map(|(k, _)| format!("{}/{n}", k + 1)).collect();
    if !missing.is_empty() {
        return Err(format!("the shards are incomplete: missing {}", missing.join(", ")));
    }
    Ok(RunManifest { shard: None, ..first.clone() })
}

/// Claims `dir` for a run's outputs: refuses a file, and a folder that holds another run
/// (a `run.json`) unless `force`, in which case the old run's `files` and manifest are removed
/// first so that a killed run never leaves a mixture that looks complete.
pub fn claim_output(dir: &Path, force: bool, files: &[&str]) -> Result<(), String> {
    localize::dataset::folder::check_output_folder(dir, force).map_err(|e| e.to_string())?;
    if dir.join(MANIFEST).exists() {
        if !force {
            return Err(format!(
                "{}: holds the results of another run ({MANIFEST}); choose another folder or pass --force to replace them",
                dir.display()
            ));
        }
        for f in std::iter::once(&MANIFEST).chain(files) {
            let p = dir.join(f);
            if p.is_file() {
                std::fs::remove_file(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create the output folder: {e}", dir.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition_the_jobs() {
        assert_eq!(Shard::parse("2/3"), Ok(Shard { k: 2, n: 3 }));
        assert!(Shard::parse("4/3").unwrap_err().contains("1..=3"));
        assert!(Shard::parse("0/3").unwrap_err().contains("1..=3"));
        assert!(Shard::parse("1/0").unwrap_err().contains("at least 1"));
        assert!(Shard::parse("x").unwrap_err().contains("K/N"));
        let shards: Vec<Shard> = (1..=3).map(|k| Shard { k, n: 3 }).collect();
        for j in 0..100 {
            assert_eq!(shards.iter().filter(|s| s.owns(j)).count(), 1);
        }
    }

    fn manifest(k: usize, seeds: u64) -> (String, RunManifest) {
        let mut s = serde_json::Map::new();
        s.insert("seeds".into(), seeds.into());
        (format!("out/{k}"), RunManifest::new("bench", s, 10, Shard { k, n: 3 }))
    }

    #[test]
    fn merge_checks_name_what_differs() {
        let all: Vec<_> = (1..=3).map(|k| manifest(k, 5)).collect();
        let merged = check_merge(&all).unwrap();
        assert_eq!(merged.shard, None);
        let e = check_merge(&[manifest(1, 5), manifest(2, 6), manifest(3, 5)]).unwrap_err();
        assert!(e.contains("settings.seeds") && e.contains("out/2"), "{e}");
        let e = check_merge(&all[..2]).unwrap_err();
        assert!(e.contains("missing 3/3"), "{e}");
        let e = check_merge(&[manifest(1, 5), manifest(1, 5), manifest(3, 5)]).unwrap_err();
        assert!(e.contains("given twice"), "{e}");
        let mut other = manifest(3, 5);
        other.1.command = "sweep".into();
        let e = check_merge(&[manifest(1, 5), manifest(2, 5), other]).unwrap_err();
        assert!(e.contains("`command`"), "{e}");
        let mut old = manifest(3, 5);
        old.1.version = "0.0.1".into();
        assert!(check_merge(&[manifest(1, 5), manifest(2, 5), old]).unwrap_err().contains("`version`"));
    }
}
