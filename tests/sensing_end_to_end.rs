//! End to end: simulated lab survey → WAVs → front-end → precision and recall; bad inputs.

use localize::dataset::echoes::Echoes;
use localize::dataset::truth::{ArrivalKind, Truth};
use localize::files::{read_json, write_wav_f32};
use localize::scoring::{ScoreSettings, score_dataset};
use localize::sensing::{CheckedFrontEnd, detect, load_survey};
use sim::acoustics::settings::CheckedSynthesis;
use sim::robot::dataset::{WriteOptions, write_dataset};
use sim::robot::settings::SurveySettings;
use sim::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("echopipe-e2e-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs the `echopipe` binary from the workspace root with `args` and then `last`.
fn echopipe(args: &[&str], last: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_echopipe")).current_dir(env!("CARGO_MANIFEST_DIR")).args(args).arg(last).output().unwrap()
}

fn lab() -> Scenario {
    Scenario::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/networks/lab.toml")).unwrap()
}

/// Writes a survey of the lab's default route into `dir`, with the lab's synthesis unless
/// another is given.
fn write_lab_survey(dir: &Path, survey: &SurveySettings, synthesis: Option<CheckedSynthesis>) {
    let net = lab();
    let synthesis = synthesis.unwrap_or_else(|| net.synthesis.clone());
    write_dataset(&net.network, net.network.default_route().unwrap(), synthesis, survey, dir, WriteOptions::default(), &|_| {}).unwrap();
}

fn lab_survey(dir: &Path, seed: u64) {
    write_lab_survey(dir, &SurveySettings { seed, ..lab().survey }, None);
}

#[test]
fn lab_at_20_db_detects_first_and_second_order_echoes_with_precision_and_recall_above_0_95() {
    for seed in [1, 2, 3] {
        let dir = tmp(&format!("lab{seed}"));
        lab_survey(&dir, seed);
        let loaded = load_survey(&dir).unwrap();
        let (echoes, _) = detect(&loaded, CheckedFrontEnd::default()).unwrap();
        let truth: Truth = read_json(&dir.join("truth.json")).unwrap();
        let s = score_dataset(&truth, &echoes, ScoreSettings::default(), &CheckedFrontEnd::default()).unwrap();
        assert!(s.precision() >= 0.95, "seed {seed}: precision {} ({s:?})", s.precision());
        assert!(s.recall() >= 0.95, "seed {seed}: recall {} ({s:?})", s.recall());
        std::fs::remove_dir_all(dir).unwrap();
    }
}

/// The wall's viscothermal dispersion delays an echo by some 4·10⁻⁴ of its path in a 150 mm
/// pipe (Kirchhoff): ranged at c, `long_pipe`'s first-order echoes beyond 25 m read a
/// centimetre or two long against their labels (c × the geometric delay); with the bore the
/// simulator writes into survey.toml, the front end takes it out.
#[test]
fn the_bore_takes_the_dispersion_out_of_far_echoes() {
    let net = Scenario::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/networks/long_pipe.toml")).unwrap();
    let dir = tmp("dispersion");
    let route = net.network.default_route().unwrap();
    let survey = SurveySettings { seed: 5, ..net.survey.clone() };
    write_dataset(&net.network, route, net.synthesis.clone(), &survey, &dir, WriteOptions::default(), &|_| {}).unwrap();
    let mut loaded = load_survey(&dir).unwrap();
    assert_eq!(loaded.survey.pipe_diameter_m, Some(0.15));
    let truth: Truth = read_json(&dir.join("truth.json")).unwrap();
    // The median of detected − labelled distance over the far first-order echoes.
    let far_bias = |echoes: &Echoes| -> f64 {
        let mut d: Vec<f64> = Vec::new();
        for (rec, pose) in echoes.recordings.iter().zip(&truth.poses) {
            for a in pose.arrivals.iter().filter(|a| a.kind == ArrivalKind::FirstOrder && a.distance_m > 25.0) {
                let near = rec.distances_m.iter().map(|x| x - a.distance_m).min_by(|p, q| p.abs().total_cmp(&q.abs()));
                d.extend(near.filter(|v| v.abs() < 0.05));
            }
        }
        assert!(d.len() >= 20, "{} far echoes matched", d.len());
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    };
    let corrected = far_bias(&detect(&loaded, CheckedFrontEnd::default()).unwrap().0);
    loaded.survey.pipe_diameter_m = None;
    let at_c = far_bias(&detect(&loaded, CheckedFrontEnd::default()).unwrap().0);
    assert!(at_c > 0.008, "ranged at c, far echoes read {at_c:.4} m long");
    assert!(corrected.abs() < 0.005, "with the bore, far echoes read {corrected:.4} m off");
    std::fs::remove_dir_all(dir).unwrap();
}

/// The exact solver's surveys (every order of reflection) detect the labelled echoes as well
/// as the path synthesizer's. Its extra detections are real echoes above the labelling order:
/// between the T and the second manhole (x > 20 m) the reverberation of orders 5 and up is
/// strong (the path response converges to the exact one only by order 12 there), and the
/// order-4 labels count those detections as false. Away from that stretch precision holds.
#[test]
fn lab_surveys_by_the_exact_solver_detect_like_the_path_synthesizer() {
    let net = lab();
    let synthesis = sim::acoustics::settings::SynthesisSettings {
        method: sim::acoustics::settings::SynthesisMethod::Exact,
        ..net.synthesis.clone().into_inner()
    }
    .check("lab.toml")
    .unwrap();
    let dir = tmp("lab_exact");
    write_lab_survey(&dir, &SurveySettings { seed: 1, ..net.survey.clone() }, Some(synthesis));
    let loaded = load_survey(&dir).unwrap();
    let (echoes, _) = detect(&loaded, CheckedFrontEnd::default()).unwrap();
    let mut truth: Truth = read_json(&dir.join("truth.json")).unwrap();
    let all = score_dataset(&truth, &echoes, ScoreSettings::default(), &CheckedFrontEnd::default()).unwrap();
    assert!(all.recall() >= 0.95, "{all:?}");
    let near = truth.poses.iter().take_while(|p| p.x_m < 18.0).count();
    assert!(near >= 8);
    truth.poses.truncate(near);
    let mut echoes = echoes;
    echoes.recordings.truncate(near);
    let first = score_dataset(&truth, &echoes, ScoreSettings::default(), &CheckedFrontEnd::default()).unwrap();
    assert!(first.precision() >= 0.9 && first.recall() >= 0.9, "{first:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// Recordings stored as 16- and 24-bit PCM give the echoes of the float ones: at the recorder's
/// 0.9 peak, 16-bit rounding noise sits near −100 dB, far below the survey's 20 dB SNR.
#[test]
fn pcm_recordings_detect_like_the_float_ones() {
    let net = lab();
    let detected = |format: localize::files::SampleFormat| {
        let dir = tmp(&format!("{format:?}"));
        write_lab_survey(&dir, &SurveySettings { seed: 3, sample_format: format, ..net.survey.clone() }, None);
        let (echoes, _) = detect(&load_survey(&dir).unwrap(), CheckedFrontEnd::default()).unwrap();
        std::fs::remove_dir_all(dir).unwrap();
        echoes.recordings
    };
    let float = detected(localize::files::SampleFormat::F32);
    for format in [localize::files::SampleFormat::Pcm16, localize::files::SampleFormat::Pcm24] {
        let pcm = detected(format);
        assert_eq!(pcm.len(), float.len());
        let (mut same, mut all) = (0, 0);
        for (a, b) in float.iter().zip(&pcm) {
            all += a.distances_m.len();
            same += a.distances_m.iter().filter(|d| b.distances_m.iter().any(|e| (*d - e).abs() < 1e-3)).count();
        }
        assert!(same as f64 >= 0.98 * all as f64, "{format:?}: {same} of {all} echoes found again within 1 mm");
    }
}

#[test]
fn bad_recordings_are_named_in_the_error() {
    let dir = tmp("bad");
    lab_survey(&dir, 1);
    // Wrong sample rate.
    write_wav_f32(&dir.join("rec_0002.wav"), &vec![0.0; 24000], 8000).unwrap();
    let e = load_survey(&dir).unwrap_err().to_string();
    assert!(e.contains("rec_0002.wav") && e.contains("8000 Hz"), "{e}");
    // NaN.
    let mut x = vec![0.0f32; 24000];
    x[10] = f32::NAN;
    write_wav_f32(&dir.join("rec_0002.wav"), &x, 16000).unwrap();
    let e = load_survey(&dir).unwrap_err().to_string();
    assert!(e.contains("rec_0002.wav") && e.contains("not a finite number"), "{e}");
    // Missing file.
    std::fs::remove_file(dir.join("rec_0002.wav")).unwrap();
    let e = load_survey(&dir).unwrap_err().to_string();
    assert!(e.contains("rec_0002.wav"), "{e}");
    // Chirp longer than the recordings.
    write_wav_f32(&dir.join("rec_0002.wav"), &vec![0.0; 24000], 16000).unwrap();
    write_wav_f32(&dir.join("chirp.wav"), &vec![0.1; 30000], 16000).unwrap();
    let loaded = load_survey(&dir).unwrap();
    let e = detect(&loaded, CheckedFrontEnd::default()).unwrap_err().to_string();
    assert!(e.contains("longer than the recordings"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn cli_ir_simulate_detect_round_trip_and_errors() {
    let out = tmp("cli");
    let ir = echopipe(&["ir", "networks/street.toml", "--at", "10", "--out"], &out.join("ir"));
    assert!(ir.status.success(), "{}", String::from_utf8_lossy(&ir.stderr));
    let arrivals: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("ir/arrivals.json")).unwrap()).unwrap();
    for key in ["position_m", "speed_of_sound_mps", "sample_rate_hz", "route_length_m", "arrivals"] {
        assert!(arrivals.get(key).is_some(), "arrivals.json lacks {key}");
    }
    let first = &arrivals["arrivals"][0];
    for key in ["delay_s", "distance_m", "amplitude", "order", "kind", "path"] {
        assert!(first.get(key).is_some(), "an arrival lacks {key}");
    }
    assert_eq!(localize::files::read_wav(&out.join("ir/ir.wav")).unwrap().sample_rate_hz, 16000);
    let sim = echopipe(&["simulate", "networks/lab.toml", "--seed", "4", "--out"], &out.join("ds"));
    assert!(sim.status.success(), "{}", String::from_utf8_lossy(&sim.stderr));
    let det = echopipe(&["detect", "--score"], &out.join("ds"));
    assert!(det.status.success(), "{}", String::from_utf8_lossy(&det.stderr));
    assert!(String::from_utf8_lossy(&det.stdout).contains("precision"));
    let echoes: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("ds/echoes.json")).unwrap()).unwrap();
    assert!(echoes["recordings"][0]["distances_m"].is_array());
    // Rerunning into the same folder refuses; a position off the route and a bad file are errors.
    let again = echopipe(&["simulate", "networks/lab.toml", "--out"], &out.join("ds"));
    assert!(!again.status.success() && String::from_utf8_lossy(&again.stderr).contains("--force"));
    let off = echopipe(&["ir", "networks/lab.toml", "--at", "99", "--out"], &out.join("x"));
    assert!(!off.status.success() && String::from_utf8_lossy(&off.stderr).contains("off the route"));
    let missing = echopipe(&["network"], Path::new("networks/nope.toml"));
    assert!(!missing.status.success() && String::from_utf8_lossy(&missing.stderr).contains("networks/nope.toml"));
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn demo_runs_end_to_end() {
    let out = tmp("demo");
    let run = echopipe(&["demo", "--out"], &out);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(text.contains("detection precision") && text.contains("detection recall"), "{text}");
    for f in ["network.svg", "ir.svg", "ir_stack.svg", "ir_stack.png", "survey/survey.toml", "survey/truth.json", "survey/echoes.json"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn sensing_study_reproduces_the_trends_of_fig_4() {
    let out = tmp("study");
    let run = echopipe(&["study", "sensing", "--out"], &out);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let csv = std::fs::read_to_string(out.join("sensing.csv")).unwrap();
    let rows: Vec<Vec<String>> = csv.lines().skip(1).map(|l| l.split(',').map(String::from).collect()).collect();
    assert_eq!(rows.len(), 18);
    let get = |study: &str, value: &str, col: usize| -> f64 {
        rows.iter().find(|r| r[0] == study && r[1] == value).unwrap()[col].parse().unwrap()
    };
    // Fig. 4(b): precision falls for short chirps while recall holds up.
    assert!(get("duration_s", "20", 3) > get("duration_s", "0.01", 3) + 0.2);
    assert!(get("duration_s", "0.5", 4) > 0.9);
    // Fig. 4(f): both fall with noise.
    assert!(get("snr_db", "60", 3) > get("snr_db", "-26", 3) + 0.3);
    assert!(get("snr_db", "60", 4) > get("snr_db", "-26", 4) + 0.2);
    assert!(out.join("sensing.svg").exists());
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn sensor_position_study_reproduces_the_trend_of_fig_4d() {
    let out = tmp("study_sensor");
    let run = echopipe(&["study", "sensor-position", "--out"], &out);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let csv = std::fs::read_to_string(out.join("sensor_position.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 14);
    // [r/a, band top, precision, recall]; per position the wide band first, then the low-passed.
    let (axis_wide, axis_low) = (&rows[0], &rows[1]);
    let (wall_wide, wall_low) = (&rows[12], &rows[13]);
    assert!(wall_wide[1] > wall_low[1]);
    // Off the axis the (1,1) mode's clutter costs precision...
    assert!(wall_wide[2] < axis_wide[2] - 0.2, "{wall_wide:?} vs {axis_wide:?}");
    // ...much less of it once the band stops below cut-on.
    assert!(axis_wide[2] - wall_wide[2] > 2.0 * (axis_low[2] - wall_low[2]), "{rows:?}");
    assert!(wall_low[2] > wall_wide[2] + 0.15);
    // On the axis the two bands see the same echoes.
    assert!((axis_wide[3] - axis_low[3]).abs() < 0.1);
    assert!(out.join("sensor_position.svg").exists() && out.join("sensor_position_envelopes.png").exists());
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn ir_command_offers_both_methods_and_rejects_a_bad_sensor_position() {
    let exact = tmp("ir_exact");
    let run = echopipe(&["ir", "networks/lab.toml", "--at", "9", "--method", "exact", "--out"], &exact);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stdout).contains("exact method"));
    let paths = tmp("ir_paths");
    assert!(echopipe(&["ir", "networks/lab.toml", "--at", "9", "--method", "paths", "--out"], &paths).status.success());
    let read = |d: &Path| -> Vec<f32> { hound::WavReader::open(d.join("ir.wav")).unwrap().samples::<f32>().map(|s| s.unwrap()).collect() };
    let (e, p) = (read(&exact), read(&paths));
    assert_eq!(e.len(), p.len());
    // The strongest echo (the manhole 9 m away, at 2·9/c) is the same in both.
    let peak = |h: &[f32]| (0..h.len()).max_by(|&a, &b| h[a].abs().total_cmp(&h[b].abs())).unwrap();
    assert!((peak(&e) as i64 - peak(&p) as i64).abs() <= 1);
    assert!((peak(&e) as f64 / 16000.0 - 18.0 / 343.0).abs() < 0.002);
    // --direct adds the direct sound, a unit sample at t = 0, and changes nothing else.
    let direct = tmp("ir_direct");
    assert!(echopipe(&["ir", "networks/lab.toml", "--at", "9", "--method", "exact", "--direct", "--out"], &direct).status.success());
    let d = read(&direct);
    assert!((d[0] - e[0] - 1.0).abs() < 1e-6 && d[1..] == e[1..]);
    // The T-joint option moves the lateral's echoes, not the manhole's.
    let tee = tmp("ir_tee");
    assert!(
        echopipe(&["ir", "networks/lab.toml", "--at", "9", "--method", "exact", "--junction", "t-joint", "--out"], &tee).status.success()
    );
    let t = read(&tee);
    assert_eq!(peak(&t), peak(&e));
    assert!(t.iter().zip(&e).any(|(a, b)| (a - b).abs() > 1e-4));
    let bad = tmp("ir_bad");
    let run = echopipe(&["ir", "networks/lab.toml", "--at", "9", "--sensor-radius-ratio", "1.5", "--out"], &bad);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("--sensor-radius-ratio must lie in [0, 1]"));
    for d in [exact, paths, direct, tee] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
