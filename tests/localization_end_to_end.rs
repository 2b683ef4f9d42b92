//! End to end: WAVs → echoes → localization on the lab network; the sweep's CSV and its
//! determinism; the reduced case-d sweep.

use localize::dataset::truth::Truth;
use localize::files::read_json;
use localize::sensing::{CheckedFrontEnd, detect, load_survey};
use localize::slam::metrics::{median, metrics};
use localize::slam::{Algorithm, Input, Localizer, Priors};
use sim::robot::dataset::{WriteOptions, write_dataset};
use sim::robot::settings::SurveySettings;
use sim::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("echopipe-loc-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn echopipe(args: &[&str], last: &Path, threads: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_echopipe"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RAYON_NUM_THREADS", threads)
        .args(args)
        .arg(last)
        .output()
        .unwrap()
}

/// Error rates of echo-slam and odometry on one simulated lab survey, from its WAVs.
fn lab_run(seed: u64) -> (f64, f64, f64) {
    let net = Scenario::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/networks/lab.toml")).unwrap();
    let dir = tmp(&format!("lab{seed}"));
    let s = SurveySettings { seed, ..net.survey.clone() };
    write_dataset(&net.network, net.network.default_route().unwrap(), net.synthesis.clone(), &s, &dir, WriteOptions::default(), &|_| {})
        .unwrap();
    let loaded = load_survey(&dir).unwrap();
    let (echoes, _) = detect(&loaded, CheckedFrontEnd::default()).unwrap();
    let truth: Truth = read_json(&dir.join("truth.json")).unwrap();
    let x: Vec<f64> = truth.poses.iter().map(|p| p.x_m).collect();
    let input = Input::from_dataset(&loaded.survey, &echoes, Priors::StartAndEnd).unwrap();
    let loc = Localizer::default();
    let adv = metrics(&loc.localize(&input, Algorithm::EchoSlam, None).unwrap().x, &x);
    let odo = metrics(&loc.localize(&input, Algorithm::Odometry, None).unwrap().x, &x);
    std::fs::remove_dir_all(dir).unwrap();
    (adv.error_rate, odo.error_rate, adv.median_error_m)
}

/// On the lab network at its default noise (σu = 0.5 m, 20 dB), from the WAVs, with both ends
/// known: over eight surveys echo-slam's mean error rate is at most 0.03, at most one survey
/// exceeds 0.05, and every survey is better than odometry. (Over the 72 surveys of
/// docs/results.md 12 exceed 0.05, one in six: eight surveys expect 1.3 such, and the bench,
/// not this test, measures the rate; seeds 1–8 give at most one.)
#[test]
fn lab_surveys_from_wavs_localize_with_a_low_error_rate() {
    let runs: Vec<(f64, f64, f64)> = (1..=8).map(lab_run).collect();
    let mean = runs.iter().map(|r| r.0).sum::<f64>() / runs.len() as f64;
    assert!(mean <= 0.03, "mean echo-slam error rate {mean} ({runs:?})");
    assert!(runs.iter().filter(|r| r.0 > 0.05).count() <= 1, "{runs:?}");
    for (seed, &(es, odo, med)) in (1..).zip(&runs) {
        assert!(es < odo, "seed {seed}: echo-slam {es} vs odometry {odo}");
        assert!(med < 0.05, "seed {seed}: median error {med} m");
    }
    let odo: Vec<f64> = runs.iter().map(|r| r.1).collect();
    assert!(median(&odo) > 0.3, "odometry alone should fail often here: {odo:?}");
}

#[test]
fn localize_command_writes_result_json_and_pictures() {
    let out = tmp("cmd");
    let sim = echopipe(&["simulate", "networks/long_pipe.toml", "--measurements-only", "--sigma-u", "1.0", "--out"], &out, "2");
    assert!(sim.status.success(), "{}", String::from_utf8_lossy(&sim.stderr));
    let echoes = out.join("echoes.json");
    // Its manifest names poses, not files that do not exist; detection says why it cannot run.
    let manifest = std::fs::read_to_string(out.join("survey.toml")).unwrap();
    assert!(manifest.contains("measurement_level = true") && !manifest.contains(".wav"), "{manifest}");
    let det = echopipe(&["detect", "--out", &out.join("x.json").display().to_string()], &out, "2");
    assert!(
        !det.status.success() && String::from_utf8_lossy(&det.stderr).contains("measurement_level"),
        "{}",
        String::from_utf8_lossy(&det.stderr)
    );
    let run = echopipe(&["localize", &out.display().to_string(), "--echoes"], &echoes, "2");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("localize_echo-slam/result.json")).unwrap()).unwrap();
    for key in ["algorithm", "poses", "sections", "map", "metrics"] {
        assert!(r.get(key).is_some(), "result.json lacks {key}");
    }
    for key in ["recording", "x_m", "sigma_m", "off_probability"] {
        assert!(r["poses"][0].get(key).is_some(), "a pose lacks {key}");
    }
    for key in ["error_rate", "median_error_m", "mean_error_m", "max_error_m"] {
        assert!(r["metrics"].get(key).is_some(), "metrics lack {key}");
    }
    assert!(r["metrics"]["median_error_m"].as_f64().unwrap() < 0.2);
    let feats = r["map"]["features"].as_array().unwrap();
    assert!(feats.iter().filter(|f| f["matched"] == true && f["l_m"].as_f64().unwrap() > 1.0).count() >= 4, "{feats:?}");
    for f in ["trajectory.svg", "map.svg", "map.png"] {
        assert!(out.join("localize_echo-slam").join(f).exists(), "{f} missing");
    }
    assert_eq!(r["priors"], "start");
    assert!(r["tool"].as_str().is_some_and(|t| t.starts_with("echopipe ")));
    // The settings the run used, every algorithm's.
    assert!(
        r["settings"]["echo_slam"]["beam"].as_u64().is_some() && r["settings"]["paper"]["gnc"]["threshold"].as_f64().is_some(),
        "{}",
        r["settings"]
    );
    for p in r["poses"].as_array().unwrap() {
        let (x, t, e) = (p["x_m"].as_f64().unwrap(), p["true_x_m"].as_f64().unwrap(), p["error_m"].as_f64().unwrap());
        assert!((e - (x - t).abs()).abs() < 1e-12, "{p:?}");
    }
    // Without --echoes, DIR/echoes.json is used (this dataset has no recordings to detect in),
    // and --end-known writes beside the x₀-only result instead of over it.
    let ends = echopipe(&["localize", "--end-known"], &out, "2");
    assert!(ends.status.success(), "{}", String::from_utf8_lossy(&ends.stderr));
    assert!(String::from_utf8_lossy(&ends.stderr).contains("echoes from"), "{}", String::from_utf8_lossy(&ends.stderr));
    let r2: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("localize_echo-slam_ends/result.json")).unwrap()).unwrap();
    assert_eq!(r2["priors"], "start_and_end");
    assert!(r2["echoes"].as_str().is_some_and(|e| e.ends_with("echoes.json")), "{}", r2["echoes"]);
    let again: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("localize_echo-slam/result.json")).unwrap()).unwrap();
    assert_eq!(again["priors"], "start", "the x₀-only result was overwritten");
    let bad = echopipe(&["localize", &out.display().to_string(), "--algorithm", "magic", "--echoes"], &echoes, "2");
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("echo-slam, advanced, simple"));
    std::fs::remove_dir_all(out).unwrap();
}

fn csv_rows(text: &str) -> Vec<Vec<String>> {
    text.lines().skip(1).map(|l| l.split(',').map(String::from).collect()).collect()
}

#[test]
fn sweep_csv_has_the_schema_and_is_deterministic_across_thread_counts() {
    let (a, b) = (tmp("sw1"), tmp("sw2"));
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let run = echopipe(&["sweep", "--figure", "table2", "--trials", "3", "--seed", "5", "--out"], dir, threads);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    }
    let text = std::fs::read_to_string(a.join("sweep.csv")).unwrap();
    assert_eq!(text.lines().next().unwrap(), "figure,case,algorithm,parameter,value,trial,error_rate,median_error_m,mean_error_m,error");
    // 4 settings × 3 trials × 4 algorithms (echo-slam, simple, advanced, odometry).
    assert_eq!(csv_rows(&text).len(), 4 * 3 * 4);
    assert_eq!(text, std::fs::read_to_string(b.join("sweep.csv")).unwrap());
    assert!(a.join("sweep.svg").exists() && a.join("summary.md").exists());
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

/// A reduced case-d sweep (the journal's settings, x₀ known only): Advanced's median error rate
/// is 0 at σu = 1.0 m and its median error at most 0.03 m; Simple is clearly worse.
#[test]
fn reduced_case_d_sweep_advanced_has_zero_median_error_rate_at_one_metre() {
    let out = tmp("cased");
    let run = echopipe(&["sweep", "--figure", "table2", "--trials", "7", "--out"], &out, "2");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let rows = csv_rows(&std::fs::read_to_string(out.join("sweep.csv")).unwrap());
    let col = |alg: &str, value: &str, c: usize| -> Vec<f64> {
        rows.iter().filter(|r| r[2] == alg && r[4] == value).map(|r| r[c].parse().unwrap()).collect()
    };
    assert_eq!(median(&col("advanced", "1.0", 6)), 0.0);
    assert!(median(&col("advanced", "1.0", 7)) <= 0.03, "{:?}", col("advanced", "1.0", 7));
    assert!(median(&col("simple", "1.0", 6)) > 0.3);
    std::fs::remove_dir_all(out).unwrap();
}

/// The Markdown table following the first line of `text` that contains `marker`: its header
/// cells and its rows of cells.
fn table_after(text: &str, marker: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let start = text.find(marker).unwrap_or_else(|| panic!("no `{marker}` in the text"));
    let cells = |l: &str| l.trim().trim_matches('|').split('|').map(|c| c.trim().to_string()).collect::<Vec<_>>();
    let mut lines = text[start..].lines().skip_while(|l| !l.starts_with('|'));
    let header = cells(lines.next().unwrap_or_default());
    let rows = lines.skip(1).take_while(|l| l.starts_with('|')).map(cells).collect();
    (header, rows)
}

/// The paper's Advanced algorithm reproduces the journal's Table II exactly as
/// docs/results.md documents it (the regression test of its figures): the sweep's summary and
/// the documented table agree cell for cell in the advanced column.
#[test]
fn the_papers_advanced_reproduces_the_documented_table_ii() {
    let out = tmp("tableii");
    let run = echopipe(&["sweep", "--figure", "table2", "--out"], &out, "2");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results.md")).unwrap();
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let (dh, drows) = table_after(&docs, "echopipe sweep --figure table2`");
    let (sh, srows) = table_after(&summary, "# Sweep table2");
    let (dc, sc) = (dh.iter().position(|h| h == "advanced").unwrap(), sh.iter().position(|h| h == "advanced").unwrap());
    assert_eq!(drows.len(), srows.len());
    for (d, s) in drows.iter().zip(&srows) {
        assert_eq!(d[0], s[0], "the rows are the same σu");
        assert_eq!(d[dc], s[sc], "advanced at σu = {}: documented {}, swept {}", d[0], d[dc], s[sc]);
    }
    std::fs::remove_dir_all(out).unwrap();
}
