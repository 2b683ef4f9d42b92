//! Virtual robot surveys: convolution oracle, SNR, determinism, manifest round trip, bad input.

use localize::dataset::survey::Survey;
use localize::dataset::truth::Truth;
use sim::acoustics::synthesizer::{LEAD_SAMPLES, Synthesizer};
use sim::robot::chirp::chirp;
use sim::robot::dataset::{DatasetSummary, WriteOptions, write_dataset};
use sim::robot::noise::power;
use sim::robot::recording::{Convolver, record};
use sim::robot::settings::SurveySettings;
use sim::scenario::Scenario;
use std::path::{Path, PathBuf};

fn lab() -> Scenario {
    Scenario::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../networks/lab.toml")).unwrap()
}

/// Writes a survey of the scenario's default route with its own synthesis, no progress bar.
fn write(net: &Scenario, s: &SurveySettings, dir: &Path, options: WriteOptions) -> sim::error::Result<DatasetSummary> {
    write_dataset(&net.network, net.network.default_route().unwrap(), net.synthesis.clone(), s, dir, options, &|_| {})
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("echopipe-survey-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn naive_convolution(x: &[f64], h: &[f64], n: usize) -> Vec<f64> {
    (0..n).map(|k| (0..=k.min(x.len() - 1)).filter(|&j| k - j < h.len()).map(|j| x[j] * h[k - j]).sum()).collect()
}

#[test]
fn recording_equals_naive_time_domain_convolution() {
    let net = lab();
    let s = SurveySettings {
        snr_db: 300.0,
        hum_harmonics: 0,
        recording_s: 0.3,
        chirp: sim::robot::settings::ChirpSettings { duration_s: 0.1, ..Default::default() },
        ..SurveySettings::default()
    };
    let mut synthesis = net.synthesis.clone().into_inner();
    synthesis.duration_s = 0.2;
    let synth = Synthesizer::new(&net.network, net.network.default_route().unwrap(), synthesis.check("<test>").unwrap());
    let ir = synth.impulse_response(5.0).unwrap();
    let x = chirp(&s.chirp, 16000);
    let conv = Convolver::new(&x, ir.samples.len() + 1);
    let rec = record(&conv, &ir.samples, LEAD_SAMPLES, &s, 0);
    let mut h = ir.samples.clone();
    h[LEAD_SAMPLES] += 1.0;
    // The response starts LEAD_SAMPLES before t = 0, the recording at t = 0.
    let oracle = naive_convolution(&x, &h, rec.samples.len() + LEAD_SAMPLES).split_off(LEAD_SAMPLES);
    let scale = oracle.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let err = rec.samples.iter().zip(&oracle).fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(err / scale < 1e-6, "relative error {}", err / scale);
}

#[test]
fn noise_meets_the_requested_snr() {
    let net = lab();
    let synth = Synthesizer::new(&net.network, net.network.default_route().unwrap(), net.synthesis.clone());
    let ir = synth.impulse_response(8.0).unwrap();
    for (snr, colour) in [(20.0, "white"), (0.0, "pink"), (-12.0, "brown")] {
        let mut s = SurveySettings { snr_db: snr, hum_harmonics: 0, ..SurveySettings::default() };
        s.noise = toml::Value::String(colour.into()).try_into().unwrap();
        let conv = Convolver::new(&chirp(&s.chirp, 16000), ir.samples.len() + 1);
        let noisy = record(&conv, &ir.samples, LEAD_SAMPLES, &s, 3);
        let clean = record(&conv, &ir.samples, LEAD_SAMPLES, &SurveySettings { snr_db: 400.0, ..s.clone() }, 3);
        let noise: Vec<f64> = noisy.samples.iter().zip(&clean.samples).map(|(a, b)| a - b).collect();
        let measured = 10.0 * (power(&clean.samples) / power(&noise)).log10();
        assert!((measured - snr).abs() < 0.2, "{colour}: {measured} dB vs {snr} dB");
    }
}

fn bytes_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap()))
        .collect();
    v.sort();
    v
}

#[test]
fn same_seed_gives_identical_bytes_whatever_the_thread_count() {
    let net = lab();
    let s = SurveySettings { step_m: 4.0, ..SurveySettings::default() };
    let run = |dir: &Path, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| write(&net, &s, dir, WriteOptions::default())).unwrap();
    };
    let (a, b, c) = (tmp("t1"), tmp("t2"), tmp("t3"));
    run(&a, 1);
    run(&b, 2);
    run(&c, 2);
    assert_eq!(bytes_of(&a), bytes_of(&b));
    assert_eq!(bytes_of(&b), bytes_of(&c));
    // The manifest reads back, and holds what the robot knows and nothing else.
    let survey = Survey::from_file(&a.join("survey.toml")).unwrap();
    let truth: Truth = serde_json::from_slice(&std::fs::read(a.join("truth.json")).unwrap()).unwrap();
    assert_eq!(survey.recordings.len(), truth.poses.len());
    assert_eq!(survey.start_position_m, truth.poses[0].x_m);
    assert_eq!(survey.end_position_m, Some(truth.poses[truth.poses.len() - 1].x_m));
    assert!((truth.poses[truth.poses.len() - 1].x_m - 27.1).abs() < 1e-9);
    assert!(!std::fs::read_to_string(a.join("survey.toml")).unwrap().contains("x_m"));
    // A different seed changes the recordings.
    let d = tmp("t4");
    write(&net, &SurveySettings { seed: 2, ..s.clone() }, &d, WriteOptions::default()).unwrap();
    assert_ne!(bytes_of(&a), bytes_of(&d));
    // A rerun into the same folder refuses to mix datasets, unless forced.
    let e = write(&net, &s, &a, WriteOptions::default()).unwrap_err().to_string();
    assert!(e.contains("refusing to mix datasets"), "{e}");
    write(&net, &s, &a, WriteOptions { force: true, write_ir: false }).unwrap();
    for dir in [a, b, c, d] {
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// The exact solver with an off-axis sensor is as deterministic as the path synthesizer.
#[test]
fn exact_off_axis_surveys_give_identical_bytes_whatever_the_thread_count() {
    let net = lab();
    let s = SurveySettings { step_m: 6.0, ..SurveySettings::default() };
    let mut synthesis = net.synthesis.clone().into_inner();
    synthesis.method = sim::acoustics::settings::SynthesisMethod::Exact;
    synthesis.sensor_radius_ratio = 0.7;
    let run = |dir: &Path, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            write_dataset(
                &net.network,
                net.network.default_route().unwrap(),
                synthesis.clone().check("lab.toml").unwrap(),
                &s,
                dir,
                WriteOptions { write_ir: true, force: false },
                &|_| {},
            )
        })
        .unwrap();
    };
    let (a, b) = (tmp("x1"), tmp("x2"));
    run(&a, 1);
    run(&b, 2);
    assert_eq!(bytes_of(&a), bytes_of(&b));
    assert!(a.join("ir_0000.wav").exists());
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn recordings_stay_within_full_scale() {
    let net = lab();
    let dir = tmp("scale");
    let s = SurveySettings { step_m: 6.0, snr_db: -5.0, ..SurveySettings::default() };
    write(&net, &s, &dir, WriteOptions::default()).unwrap();
    let w = localize::files::read_wav(&dir.join("rec_0000.wav")).unwrap();
    assert!(w.samples.iter().all(|v| v.abs() <= 0.9 + 1e-6));
    assert_eq!(w.samples.len(), 24000);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_survey_settings_name_the_field() {
    let check = |s: SurveySettings, field: &str, words: &str| {
        let e = s.check(27.6, "lab.toml", &sim::limits::Limits::default()).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(words), "{e}");
    };
    let d = SurveySettings::default;
    check(
        SurveySettings { chirp: sim::robot::settings::ChirpSettings { end_hz: 9000.0, ..Default::default() }, ..d() },
        "chirp.end_hz",
        "Nyquist",
    );
    check(SurveySettings { recording_s: 0.5, ..d() }, "recording_s", "longer than the chirp");
    check(SurveySettings { step_m: 40.0, ..d() }, "step_m", "longer than");
    check(SurveySettings { sigma_u_m: -0.1, ..d() }, "sigma_u_m", "≥ 0");
    check(SurveySettings { snr_db: f64::NAN, ..d() }, "snr_db", "number of dB");
    // An unknown field in a [survey] table is named.
    let t: toml::Table = toml::from_str("stepp_m = 2.0").unwrap();
    let e = SurveySettings::from_table(Some(&t), "lab.toml").unwrap_err().to_string();
    assert!(e.contains("lab.toml") && e.contains("stepp_m"), "{e}");
    // An output folder that is a file.
    let f = std::env::temp_dir().join(format!("echopipe-a-file-{}", std::process::id()));
    std::fs::write(&f, b"x").unwrap();
    let net = lab();
    let e = write(&net, &d(), &f, WriteOptions::default()).unwrap_err().to_string();
    assert!(e.contains("is a file"), "{e}");
    assert_eq!(std::fs::read(&f).unwrap(), b"x", "nothing already written is lost");
    std::fs::remove_file(f).unwrap();
}

/// The size of every file of `dir` whose name satisfies `pick`.
fn bytes(dir: &Path, pick: impl Fn(&str) -> bool) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_str().is_some_and(&pick))
        .map(|e| e.metadata().unwrap().len())
        .sum()
}

/// At the default settings the labels of every shipped layout take at most a quarter of its
/// WAV bytes, and keep every first-order arrival and every arrival above the floor; with
/// `labels = "full"`, arrivals.csv holds every arrival (more rows than truth.json lists).
#[test]
fn labels_are_compact_and_complete_for_what_is_scored() {
    let shipped = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../networks")).unwrap();
    let mut layouts: Vec<PathBuf> = shipped.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect();
    layouts.sort();
    assert!(layouts.len() >= 4);
    for path in layouts {
        let net = Scenario::from_file(&path).unwrap();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let dir = tmp(&format!("labels-{name}"));
        let s = net.survey.clone();
        let full = SurveySettings { labels: sim::robot::settings::Labels::Full, ..s.clone() };
        write(&net, &full, &dir, WriteOptions::default()).unwrap();
        let wav = bytes(&dir, |n| n.ends_with(".wav"));
        let truth_bytes = bytes(&dir, |n| n == "truth.json");
        assert!(truth_bytes * 4 <= wav, "{name}: truth.json {truth_bytes} bytes, WAVs {wav}");
        let truth: Truth = serde_json::from_slice(&std::fs::read(dir.join("truth.json")).unwrap()).unwrap();
        let csv = std::fs::read_to_string(dir.join("arrivals.csv")).unwrap();
        let rows: Vec<&str> = csv.lines().skip(1).collect();
        let listed: usize = truth.poses.iter().map(|p| p.arrivals.len()).sum();
        assert!(rows.len() > listed, "{name}: {} rows, {listed} listed", rows.len());
        // Every row of order 1, or at least the floor strong, is listed in truth.json.
        let columns: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let col = |n: &str| columns.iter().position(|c| *c == n).unwrap();
        let (pose, order, amp) = (col("pose"), col("order"), col("amplitude"));
        let mut kept = 0;
        for r in &rows {
            let f: Vec<&str> = r.split(',').collect();
            if f[order] == "1" || f[amp].parse::<f64>().unwrap().abs() >= s.label_floor {
                kept += 1;
            }
            assert!(f[pose].parse::<usize>().unwrap() < truth.poses.len());
        }
        assert_eq!(kept, listed, "{name}");
        // Without `full`, no arrivals.csv: a compact rerun removes the old one.
        write(&net, &s, &dir, WriteOptions { force: true, write_ir: false }).unwrap();
        assert!(!dir.join("arrivals.csv").exists(), "{name}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Labels larger than `max_label_bytes` are refused before anything is written.
#[test]
fn labels_beyond_the_limit_are_refused_before_writing() {
    let net = lab();
    let dir = tmp("label-limit");
    let s = SurveySettings { max_label_bytes: Some(10_000), ..SurveySettings::default() };
    let e = write(&net, &s, &dir, WriteOptions::default()).unwrap_err().to_string();
    assert!(e.contains("max_label_bytes = 10000") && e.contains("truth.json"), "{e}");
    let left: Vec<String> = std::fs::read_dir(&dir)
        .map(|d| d.flatten().map(|e| e.file_name().to_string_lossy().to_string()).filter(|n| !n.starts_with('.')).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "{left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
