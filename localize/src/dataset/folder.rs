//! Dataset folders: who may write into them, and what a writer may replace.
//!
//! A dataset is a folder with a `survey.toml`. Writing one follows five rules, so that a
//! dataset can be neither destroyed nor mixed with another:
//!
//! 1. **One writer at a time.** A writer claims the folder with a lock file
//!    ([`LOCK_FILE`]) holding its process id; a second writer refuses, naming the first. A lock
//!    whose process has ended is stale and is taken over.
//! 2. **Temporary files of dead runs are removed** when a folder is claimed (every file is
//!    written as `.NAME.PID.tmp` and renamed, see [`crate::files`]).
//! 3. **Only empty folders without `--force`.** A folder that holds anything but a lock and
//!    stale temporaries is refused unless `force`, whether it holds a dataset or someone
//!    else's files.
//! 4. **A replaced dataset never looks complete.** With `force`, the old `survey.toml`,
//!    `truth.json` and `echoes.json` (and `echoes.csv`) are removed before any recording is replaced; the new
//!    `survey.toml` is written last. A run killed part-way leaves a folder without a manifest,
//!    which no command reads as a dataset.
//! 5. **Nothing is deleted that is not a dataset's.** The files a writer may delete are those
//!    of the dataset it replaces (named in its `survey.toml`, or recorded in [`MARKER_FILE`]
//!    by an earlier writer, even one that was killed); other files are at most overwritten
//!    when they bear a name the new dataset needs (and only with `force`).
//!
//! The commands that write next to datasets (`detect --out`, `localize --out`, `ir --out`,
//! `network --svg`) check their destination with [`check_output_file`] and
//! [`check_output_folder`].
//!
//! Process liveness is read from `/proc` on Linux and from `kill -0` elsewhere; a process id
//! reused by an unrelated process keeps a lock alive until it is removed by hand (the error
//! says how).

use crate::dataset::survey::Survey;
use crate::error::{LocalizeError, Result};
use crate::files::write_json_atomic;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The lock file of a folder being written.
pub const LOCK_FILE: &str = ".echopipe.lock";
/// The record of the files a writer wrote (or was about to write) into a folder.
pub const MARKER_FILE: &str = ".echopipe-dataset.json";
/// The files that make a folder look like a complete dataset (and the table of its echoes):
/// removed first when replaced.
pub const MANIFEST_FILES: [&str; 4] = ["survey.toml", "truth.json", "echoes.json", "echoes.csv"];

#[derive(Debug, Serialize, Deserialize)]
struct Marker {
    written_by: String,
    files: BTreeSet<String>,
}

/// Whether process `pid` is running.
fn alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if Path::new("/proc/self").exists() {
        return Path::new(&format!("/proc/{pid}")).exists();
    }
    std::process::Command::new("kill")
        .args(["-0", &pid.to_string()])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// The process id in a temporary file name `.NAME.PID.tmp`.
fn temporary_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?.strip_suffix(".tmp")?;
    rest.rsplit_once('.')?.1.parse().ok()
}

/// Removes the temporary files of processes that have ended.
fn remove_stale_temporaries(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir).map_err(|e| LocalizeError::io(dir, e))?.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if temporary_owner(&name).is_some_and(|pid| !alive(pid)) {
            std::fs::remove_file(e.path()).map_err(|err| LocalizeError::io(e.path(), err))?;
        }
    }
    Ok(())
}

/// The files of the dataset in `dir` (empty when there is none): those recorded by earlier
/// writers, and those its `survey.toml` names.
fn dataset_files(dir: &Path) -> BTreeSet<String> {
    let mut files = BTreeSet::new();
    if let Ok(m) = crate::files::read_json::<Marker>(&dir.join(MARKER_FILE)) {
        files.extend(m.files);
    }
    if let Ok(s) = Survey::from_file(&dir.join("survey.toml")) {
        files.insert("survey.toml".into());
        files.insert("truth.json".into());
        files.insert(s.chirp_file.clone());
        for r in &s.recordings {
            files.insert(r.file.clone());
            if let Some(i) = r.file.strip_prefix("rec_") {
                files.insert(format!("ir_{i}"));
            }
        }
    }
    files.retain(|f| is_plain_name(f));
    files
}

/// A file name without folders (survey.toml may name `../x.wav`; such files are not the
/// folder's to delete).
fn is_plain_name(f: &str) -> bool {
    !f.is_empty() && Path::new(f).file_name().is_some_and(|n| n == std::ffi::OsStr::new(f)) && f != "." && f != ".."
}

/// Whether `dir` holds a dataset (a `survey.toml`, or the record of a writer).
pub fn is_dataset(dir: &Path) -> bool {
    dir.join("survey.toml").is_file() || dir.join(MARKER_FILE).is_file()
}

/// A folder claimed for writing a dataset; the claim ends (the lock is removed) on drop.
#[derive(Debug)]
pub struct DatasetWriter {
    dir: PathBuf,
    lock: PathBuf,
    /// Files of the dataset being replaced, which this writer may delete.
    replaced: BTreeSet<String>,
    /// Files of the new dataset.
    files: BTreeSet<String>,
    /// Whether the claim created the folder (removed again if the writer leaves it empty).
    created: bool,
}

impl DatasetWriter {
    /// Claims `dir` (created if missing) for a new dataset: takes the lock, removes stale
    /// temporaries, refuses a non-empty folder unless `force`, and with `force` removes the old
    /// manifest files before anything else is written (rules 1–4 of the module docs).
    pub fn claim(dir: &Path, force: bool) -> Result<Self> {
        if dir.exists() && !dir.is_dir() {
            return Err(LocalizeError::invalid(dir, "the output folder is a file; give a folder"));
        }
        // Refused before the lock is taken, so that a refusal leaves no trace; checked again
        // under the lock, where no other writer can change the answer.
        if dir.is_dir() {
            refuse_unless_empty(dir, force)?;
        }
        let created = !dir.exists();
        std::fs::create_dir_all(dir).map_err(|e| LocalizeError::io(dir, e))?;
        let lock = take_lock(dir)?;
        let mut w = DatasetWriter { dir: dir.to_path_buf(), lock, replaced: BTreeSet::new(), files: BTreeSet::new(), created };
        remove_stale_temporaries(dir)?;
        refuse_unless_empty(dir, force)?;
        let replacing = is_dataset(dir);
        w.replaced = dataset_files(dir);
        w.replaced.insert(MARKER_FILE.into());
        for name in MANIFEST_FILES {
            let p = dir.join(name);
            // The manifest files of a dataset go first (echoes.json too: it was detected in
            // the old recordings); survey.toml goes whoever wrote it, as it is what makes a
            // folder a dataset.
            if p.exists() && (replacing || name == "survey.toml") {
                std::fs::remove_file(&p).map_err(|e| LocalizeError::io(&p, e))?;
            }
        }
        Ok(w)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Announces the files the new dataset will hold, before any is written: they are recorded
    /// in [`MARKER_FILE`] with those of the dataset being replaced, so that a run killed
    /// part-way leaves a record of every file a later run may clean up.
    pub fn announce(&mut self, files: impl IntoIterator<Item = String>) -> Result<()> {
        self.files = files.into_iter().collect();
        let mut all: BTreeSet<String> = self.replaced.iter().filter(|f| self.dir.join(f.as_str()).exists()).cloned().collect();
        all.extend(self.files.iter().cloned());
        all.remove(MARKER_FILE);
        self.write_marker(all)
    }

    fn write_marker(&self, files: BTreeSet<String>) -> Result<()> {
        let m = Marker { written_by: format!("echopipe {}", env!("CARGO_PKG_VERSION")), files };
        write_json_atomic(&self.dir.join(MARKER_FILE), &m)
    }

    /// Deletes the files of the replaced dataset that the new one does not hold, and records
    /// only the new dataset's files. Call after the new data files are written and before
    /// the manifest.
    pub fn remove_replaced(&mut self) -> Result<()> {
        for f in self.replaced.difference(&self.files) {
            if f == MARKER_FILE {
                continue;
            }
            let p = self.dir.join(f);
            if p.is_file() {
                std::fs::remove_file(&p).map_err(|e| LocalizeError::io(&p, e))?;
            }
        }
        self.replaced.clear();
        self.write_marker(self.files.clone())
    }
}

impl Drop for DatasetWriter {
    /// Releases the lock; a folder the claim created and nothing was written into (a run
    /// refused after the claim, e.g. labels over `max_label_bytes`) is removed again.
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
        if self.created {
            // Fails, harmlessly, unless the folder is empty.
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

/// Refuses a folder holding anything but a lock and temporaries, unless `force`.
fn refuse_unless_empty(dir: &Path, force: bool) -> Result<()> {
    if force {
        return Ok(());
    }
    let mut present: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| LocalizeError::io(dir, e))?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != LOCK_FILE && temporary_owner(n).is_none())
        .collect();
    if present.is_empty() {
        return Ok(());
    }
    let what = if is_dataset(dir) {
        "already holds a dataset".to_string()
    } else {
        present.sort();
        let n = present.len();
        present.truncate(3);
        format!("is not empty and holds no echopipe dataset ({n} entries, e.g. {})", present.join(", "))
    };
    Err(LocalizeError::invalid(
        dir,
        format!(
            "{what}; refusing to mix datasets — choose an empty folder, or pass --force to replace it (files that belong to no dataset are never deleted)"
        ),
    ))
}

/// Creates the lock file of `dir`, taking over a stale one.
fn take_lock(dir: &Path) -> Result<PathBuf> {
    let lock = dir.join(LOCK_FILE);
    for _ in 0..2 {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&lock) {
            Ok(mut f) => {
                writeln!(f, "{}", std::process::id()).map_err(|e| LocalizeError::io(&lock, e))?;
                return Ok(lock);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let text = std::fs::read_to_string(&lock).unwrap_or_default();
                match text.trim().parse::<u32>() {
                    Ok(pid) if alive(pid) => {
                        return Err(LocalizeError::invalid(
                            dir,
                            format!(
                                "is being written by echopipe process {pid} (lock file {LOCK_FILE}); wait for it to finish, or delete the lock file if that process is not echopipe"
                            ),
                        ));
                    }
                    // A lock of an ended process, or one being written this instant (empty):
                    // an empty lock is only stale if it stays empty.
                    Ok(_) => {
                        let _ = std::fs::remove_file(&lock);
                    }
                    Err(_) => {
                        std::thread::sleep(std::time::Duration::from_millis(50));
                        if std::fs::read_to_string(&lock).unwrap_or_default().trim().is_empty() {
                            let _ = std::fs::remove_file(&lock);
                        }
                    }
                }
            }
            Err(e) => return Err(LocalizeError::io(&lock, e)),
        }
    }
    Err(LocalizeError::invalid(dir, format!("cannot take the lock file {LOCK_FILE}: another writer keeps taking it")))
}

/// Refuses to write `path` over a file of a dataset (its manifest, chirp, recordings, truth,
/// or the echoes a measurement-level dataset was made of) unless `force`.
pub fn check_output_file(path: &Path, force: bool) -> Result<()> {
    if force {
        return Ok(());
    }
    if path.is_dir() {
        return Err(LocalizeError::invalid(path, "is a folder; give a file name"));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return Err(LocalizeError::invalid(path, "is not a file name"));
    };
    if name == MARKER_FILE || name == LOCK_FILE || (is_dataset(dir) && dataset_files(dir).contains(&name)) {
        return Err(LocalizeError::invalid(
            path,
            "is a file of the dataset in its folder; refusing to overwrite it — choose another name, or pass --force",
        ));
    }
    Ok(())
}

/// Refuses to write outputs into a folder that holds a dataset unless `force`.
pub fn check_output_folder(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(LocalizeError::invalid(dir, "the output folder is a file; give a folder"));
    }
    if !force && is_dataset(dir) {
        return Err(LocalizeError::invalid(
            dir,
            "holds a dataset; refusing to write other outputs into it — choose another folder, or pass --force",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("echopipe-folder-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn temporary_names_carry_their_process() {
        assert_eq!(temporary_owner(".rec_0001.wav.1234.tmp"), Some(1234));
        assert_eq!(temporary_owner("rec_0001.wav"), None);
        assert_eq!(temporary_owner(".x.tmp"), None);
    }

    #[test]
    fn a_second_writer_is_refused_and_the_lock_ends_with_the_first() {
        let d = tmp("lock");
        let w = DatasetWriter::claim(&d, false).unwrap();
        let e = DatasetWriter::claim(&d, true).unwrap_err().to_string();
        assert!(e.contains(&format!("process {}", std::process::id())) && e.contains(LOCK_FILE), "{e}");
        drop(w);
        assert!(!d.join(LOCK_FILE).exists());
        // The folder the first claim created, left empty, went with its lock.
        assert!(!d.exists());
        std::fs::create_dir_all(&d).unwrap();
        drop(DatasetWriter::claim(&d, false).unwrap());
        assert!(d.is_dir(), "a folder the writer did not create is kept");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_stale_lock_and_stale_temporaries_are_cleared() {
        let d = tmp("stale");
        std::fs::create_dir_all(&d).unwrap();
        // Process ids above the kernel's pid_max (2^22) never run.
        std::fs::write(d.join(LOCK_FILE), "4999999\n").unwrap();
        std::fs::write(d.join(".rec_0001.wav.4999999.tmp"), "half").unwrap();
        let _w = DatasetWriter::claim(&d, false).unwrap();
        assert!(!d.join(".rec_0001.wav.4999999.tmp").exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn foreign_files_are_refused_then_kept_with_force() {
        let d = tmp("foreign");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("rec_0099.wav"), "theirs").unwrap();
        let e = DatasetWriter::claim(&d, false).unwrap_err().to_string();
        assert!(e.contains("not empty") && e.contains("rec_0099.wav") && e.contains("--force"), "{e}");
        let mut w = DatasetWriter::claim(&d, true).unwrap();
        w.announce(["rec_0000.wav".to_string(), "survey.toml".to_string()]).unwrap();
        w.remove_replaced().unwrap();
        assert!(d.join("rec_0099.wav").exists(), "a file of no dataset was deleted");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn outputs_over_a_dataset_are_refused() {
        let d = tmp("guard");
        let mut w = DatasetWriter::claim(&d, false).unwrap();
        w.announce(["rec_0000.wav".to_string(), "echoes.json".to_string(), "survey.toml".to_string()]).unwrap();
        drop(w);
        for f in ["rec_0000.wav", "echoes.json", MARKER_FILE] {
            let e = check_output_file(&d.join(f), false).unwrap_err().to_string();
            assert!(e.contains(f) && e.contains("--force"), "{e}");
            check_output_file(&d.join(f), true).unwrap();
        }
        check_output_file(&d.join("result.json"), false).unwrap();
        let e = check_output_folder(&d, false).unwrap_err().to_string();
        assert!(e.contains("holds a dataset"), "{e}");
        check_output_folder(&d.join("localize_echo-slam"), false).unwrap();
        std::fs::remove_dir_all(&d).unwrap();
    }
}
