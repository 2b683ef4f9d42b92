//! The fuzz targets: each draws one input from the seed corpus (mutated) or from scratch, runs
//! it through a reader and what follows it, and says whether the input was accepted or
//! refused. A panic is a finding (caught by the runner); a refusal is a correct outcome.

use crate::mutate;
use localize::dataset::echoes::Echoes;
use localize::dataset::survey::Survey;
use localize::dataset::truth::Truth;
use localize::files::read_wav;
use localize::measurement_model::PipeMap;
use localize::sensing::{CheckedFrontEnd, FrontEnd};
use localize::slam::baselines::LoopClosureTruth;
use localize::slam::{Algorithm, Input, Localizer};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use sim::acoustics::settings::SynthesisMethod;
use sim::acoustics::synthesizer::Synthesizer;
use sim::limits::Limits;
use sim::robot::chirp::chirp;
use sim::robot::measurements::{MeasurementSettings, simulate};
use sim::robot::recording::{Convolver, record};
use sim::robot::settings::SurveySettings;
use sim::robot::trajectory::drive;
use sim::scenario::Scenario;
use std::path::{Path, PathBuf};

/// What a target did with an input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Read and processed to the end.
    Accepted,
    /// Refused with an error (the message is kept for the report's examples).
    Refused(String),
}

/// The seed inputs.
#[derive(Debug, Clone)]
pub struct Corpus {
    /// Layout files (text, and the folder against which it resolves its reflection tables).
    pub layouts: Vec<(String, PathBuf)>,
    /// Survey settings files.
    pub surveys: Vec<String>,
    /// A dataset's survey.toml, echoes.json and truth.json.
    pub survey_toml: String,
    /// The dataset's echoes.json.
    pub echoes_json: String,
    /// The dataset's truth.json.
    pub truth_json: String,
    /// WAV files.
    pub wavs: Vec<Vec<u8>>,
}

impl Corpus {
    /// Reads the committed corpus (`fuzz/corpus`) and the shipped layouts (`networks/`).
    pub fn load(root: &Path) -> Result<Self, String> {
        let read_dir = |d: &Path, ext: &str| -> Result<Vec<PathBuf>, String> {
            let mut v: Vec<PathBuf> = std::fs::read_dir(d)
                .map_err(|e| format!("{}: {e}", d.display()))?
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == ext))
                .collect();
            v.sort();
            Ok(v)
        };
        let text = |p: &Path| std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()));
        let corpus = root.join("fuzz/corpus");
        let mut layouts = Vec::new();
        for p in read_dir(&root.join("networks"), "toml")?.into_iter().chain(read_dir(&corpus.join("layouts"), "toml")?) {
            layouts.push((text(&p)?, p.parent().map(Path::to_path_buf).unwrap_or_default()));
        }
        let surveys = read_dir(&corpus.join("surveys"), "toml")?.iter().map(|p| text(p)).collect::<Result<_, _>>()?;
        let wavs = read_dir(&corpus.join("wav"), "wav")?
            .iter()
            .map(|p| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display())))
            .collect::<Result<_, _>>()?;
        let d = corpus.join("dataset");
        Ok(Corpus {
            layouts,
            surveys,
            survey_toml: text(&d.join("survey.toml"))?,
            echoes_json: text(&d.join("echoes.json"))?,
            truth_json: text(&d.join("truth.json"))?,
            wavs,
        })
    }
}

/// The targets, in report order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Target {
    /// Layout loader, routes, maps and one impulse response.
    Layout,
    /// Survey settings, the drive, the chirp and one recording.
    SurveySettings,
    /// survey.toml reader.
    SurveyFile,
    /// echoes.json reader and the localizer on what it reads.
    EchoesFile,
    /// truth.json reader against its survey.
    TruthFile,
    /// WAV reader and the front end.
    Wav,
    /// Measurement-level simulator and a localizer on its output.
    Measurements,
    /// Every localizer on generated inputs.
    Localizer,
}

impl Target {
    /// Every target.
    pub const ALL: [Target; 8] = [
        Target::Layout,
        Target::SurveySettings,
        Target::SurveyFile,
        Target::EchoesFile,
        Target::TruthFile,
        Target::Wav,
        Target::Measurements,
        Target::Localizer,
    ];

    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Target::Layout => "layout",
            Target::SurveySettings => "survey-settings",
            Target::SurveyFile => "survey-file",
            Target::EchoesFile => "echoes-file",
            Target::TruthFile => "truth-file",
            Target::Wav => "wav",
            Target::Measurements => "measurements",
            Target::Localizer => "localizer",
        }
    }

    /// Extension of a saved input.
    pub fn extension(self) -> &'static str {
        match self {
            Target::Layout | Target::SurveySettings | Target::SurveyFile => "toml",
            Target::EchoesFile | Target::TruthFile => "json",
            Target::Wav => "wav",
            Target::Measurements | Target::Localizer => "txt",
        }
    }
}

/// One input of `target`: the bytes to save if it fails, and the closure that runs it.
pub struct Case {
    /// The input as a file (for a finding).
    pub bytes: Vec<u8>,
    /// Runs it.
    pub run: Box<dyn FnOnce() -> Outcome>,
}

fn refused(e: impl std::fmt::Display) -> Outcome {
    Outcome::Refused(e.to_string())
}

/// Draws one input of `target` (`scratch` is a private folder for file readers).
pub fn draw(target: Target, rng: &mut ChaCha8Rng, corpus: &Corpus, scratch: &Path) -> Case {
    match target {
        Target::Layout => {
            let (seed, dir) = &corpus.layouts[rng.random_range(0..corpus.layouts.len())];
            let text = mutate::text(rng, seed);
            let (dir, x, exact) = (dir.clone(), rng.random::<f64>(), rng.random_bool(0.05));
            Case { bytes: text.clone().into_bytes(), run: Box::new(move || layout(&text, &dir, x, exact)) }
        }
        Target::SurveySettings => {
            let seed = &corpus.surveys[rng.random_range(0..corpus.surveys.len())];
            let text = mutate::text(rng, seed);
            let route = [27.6, 75.0, 0.5, 1e5][rng.random_range(0..4)];
            Case { bytes: text.clone().into_bytes(), run: Box::new(move || survey_settings(&text, route)) }
        }
        Target::SurveyFile => {
            let text = mutate::text(rng, &corpus.survey_toml);
            let path = scratch.join("survey.toml");
            Case {
                bytes: text.clone().into_bytes(),
                run: Box::new(move || {
                    write(&path, text.as_bytes());
                    Survey::from_file(&path).map_or_else(refused, |_| Outcome::Accepted)
                }),
            }
        }
        Target::EchoesFile => {
            let text = mutate::text(rng, &corpus.echoes_json);
            let (survey_text, path) = (corpus.survey_toml.clone(), scratch.join("echoes.json"));
            let alg = Algorithm::ALL[rng.random_range(0..5)];
            Case {
                bytes: text.clone().into_bytes(),
                run: Box::new(move || {
                    write(&path, text.as_bytes());
                    let e = match Echoes::from_file(&path) {
                        Ok(e) => e,
                        Err(e) => return refused(e),
                    };
                    let survey: Survey = match toml::from_str(&survey_text) {
                        Ok(s) => s,
                        Err(e) => return refused(e),
                    };
                    let input = match Input::from_dataset(&survey, &e, localize::slam::Priors::Start) {
                        Ok(i) => i,
                        Err(e) => return refused(e),
                    };
                    Localizer::default().localize(&input, alg, None).map_or_else(refused, |_| Outcome::Accepted)
                }),
            }
        }
        Target::TruthFile => {
            let text = mutate::text(rng, &corpus.truth_json);
            let (survey_text, path) = (corpus.survey_toml.clone(), scratch.join("truth.json"));
            Case {
                bytes: text.clone().into_bytes(),
                run: Box::new(move || {
                    write(&path, text.as_bytes());
                    let survey: Survey = toml::from_str(&survey_text).expect("the corpus survey parses");
                    Truth::from_file_for(&path, &survey).map_or_else(refused, |_| Outcome::Accepted)
                }),
            }
        }
        Target::Wav => {
            let seed = &corpus.wavs[rng.random_range(0..corpus.wavs.len())];
            let bytes = mutate::wav(rng, seed);
            let path = scratch.join("rec.wav");
            let b = bytes.clone();
            Case { bytes, run: Box::new(move || wav(&path, &b)) }
        }
        Target::Measurements => {
            let (ms, map, route, seed) = measurement_case(rng);
            let alg = Algorithm::ALL[rng.random_range(0..3)];
            Case {
                bytes: format!("{ms:?}\n{map:?}\nroute {route}\nseed {seed}\n{}", alg.name()).into_bytes(),
                run: Box::new(move || measurements(&ms, &map, route, seed, alg)),
            }
        }
        Target::Localizer => {
            let (input, truth) = localizer_case(rng);
            let alg = Algorithm::ALL[rng.random_range(0..Algorithm::ALL.len())];
            Case {
                bytes: format!("{input:?}\n{truth:?}\n{}", alg.name()).into_bytes(),
                run: Box::new(move || Localizer::default().localize(&input, alg, Some(&truth)).map_or_else(refused, |_| Outcome::Accepted)),
            }
        }
    }
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("the fuzzer cannot write its scratch file {}: {e}", path.display()));
}

fn layout(text: &str, dir: &Path, at: f64, exact: bool) -> Outcome {
    let (mut net, mut s) = match Scenario::from_toml(text, "fuzz.toml", dir) {
        Ok(sc) => (sc.network, sc.synthesis.into_inner()),
        Err(e) => return refused(e),
    };
    // Keep every input quick: a search of more paths is refused (that refusal is tested too).
    net.limits.max_paths = net.limits.max_paths.min(50_000);
    let route = match net.default_route() {
        Ok(r) => r,
        Err(e) => return refused(e),
    };
    let _ = route.map(&net);
    s.duration_s = s.duration_s.min(0.25);
    let small = net.graph.node_count() + net.graph.edge_references().map(|e| e.weight().features.len()).sum::<usize>() <= 40;
    if !(exact && small) {
        s.method = SynthesisMethod::Paths;
        s.sensor_radius_ratio = 0.0;
    }
    let x = at * route.length_m;
    let s = match s.check("fuzz.toml") {
        Ok(s) => s,
        Err(e) => return refused(e),
    };
    let synth = Synthesizer::new(&net, route, s);
    synth.impulse_response(x).map_or_else(refused, |_| Outcome::Accepted)
}

fn survey_settings(text: &str, route_length_m: f64) -> Outcome {
    let table: toml::Table = match toml::from_str(text) {
        Ok(t) => t,
        Err(e) => return refused(e),
    };
    let table = match table.get("survey") {
        Some(toml::Value::Table(t)) => t.clone(),
        _ => table,
    };
    let s = match SurveySettings::from_table(Some(&table), "fuzz.toml") {
        Ok(s) => s,
        Err(e) => return refused(e),
    };
    if let Err(e) = s.check(route_length_m, "fuzz.toml", &Limits::default()) {
        return refused(e);
    }
    let traj = drive(&s, route_length_m);
    assert!(traj.positions_m.iter().all(|x| x.is_finite()), "a checked survey drove to a non-finite position");
    let x = chirp(&s.chirp, s.sample_rate_hz);
    // One recording, when it is short enough to keep the run quick.
    if s.samples_per_recording() <= 200_000.0 {
        let conv = Convolver::new(&x, 65);
        let rec = record(&conv, &[0.0; 64], 0, &s, 0);
        assert!(rec.samples.iter().all(|v| v.is_finite()), "a checked survey recorded non-finite samples");
    }
    Outcome::Accepted
}

fn wav(path: &Path, bytes: &[u8]) -> Outcome {
    write(path, bytes);
    let w = match read_wav(path) {
        Ok(w) => w,
        Err(e) => return refused(e),
    };
    let fs = w.sample_rate_hz.clamp(1000, 384_000);
    let x = chirp(
        &sim::robot::settings::ChirpSettings { duration_s: 0.05, end_hz: (fs as f64 / 2.0 * 0.9).min(2000.0), ..Default::default() },
        fs,
    );
    let fe = match FrontEnd::new(CheckedFrontEnd::default(), &x, w.samples.len().max(x.len()), fs as f64, 343.0, 27.6) {
        Ok(f) => f,
        Err(e) => return refused(e),
    };
    let p = fe.process("rec.wav", &w.samples);
    assert!(p.echoes.distances_m.iter().all(|d| d.is_finite()), "the front end found a non-finite echo");
    Outcome::Accepted
}

/// A field's usual value, or now and then (one time in eight) one of its extremes.
fn field<T: Copy>(rng: &mut ChaCha8Rng, usual: T, extremes: &[T]) -> T {
    if rng.random_bool(0.875) { usual } else { extremes[rng.random_range(0..extremes.len())] }
}

/// Settings with each field usual or at an extreme.
fn measurement_case(rng: &mut ChaCha8Rng) -> (MeasurementSettings, PipeMap, f64, u64) {
    let route = field(rng, 75.0, &[27.6, 3.0, 0.6, 1e4, -1.0, f64::NAN]);
    let ms = MeasurementSettings {
        sigma_z_m: field(rng, 0.1, &[0.0, 1e-9, 5.0, -1.0, f64::NAN, 1e300]),
        sigma_u_m: field(rng, 0.5, &[0.0, 2.0, 50.0, 1e300, f64::INFINITY]),
        theta_fp: field(rng, 8, &[0, 1, 40, 1000, 1001, u32::MAX]),
        theta_fn: field(rng, 2, &[0, 100, u32::MAX]),
        with_static: rng.random(),
        with_laterals: rng.random(),
        max_range_m: field(rng, None, &[Some(75.0), Some(0.0), Some(1e300), Some(f64::NAN)]),
        step_m: field(rng, 2.5, &[0.5, 0.01, 1e-9, 100.0, 0.0, -2.5]),
        step_jitter_m: field(rng, 0.25, &[0.0, 10.0, -1.0]),
        start_offset_m: field(rng, 0.5, &[0.0, 30.0, -1.0]),
        end_offset_m: field(rng, 0.5, &[0.0, 30.0]),
    };
    let n = rng.random_range(0..8);
    let finite = if route.is_finite() { route.abs() } else { 10.0 };
    let mut m: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * finite).collect();
    m.sort_by(f64::total_cmp);
    let l = (0..n).map(|_| field(rng, 2.0, &[0.0, 5.0, 1e6])).collect();
    (ms, PipeMap::new(m, l), route, rng.random())
}

fn measurements(ms: &MeasurementSettings, map: &PipeMap, route: f64, seed: u64, alg: Algorithm) -> Outcome {
    // Keep every input quick: a survey of more recordings is refused (that refusal is tested
    // too); the time per pose is what the localizer's bound is about.
    let limits = Limits { max_recordings: 40, ..Limits::default() };
    let checked = match ms.check(route, &limits) {
        Ok(c) => c,
        Err(e) => return refused(e),
    };
    let run = simulate(map, &checked, seed, 0);
    let input = Input::without_amplitudes(
        run.echoes,
        run.trajectory.odometry_m,
        ms.sigma_z_m,
        ms.sigma_u_m,
        run.trajectory.positions_m[0],
        None,
        ms.max_range_m.unwrap_or(route),
    );
    Localizer::default().localize(&input, alg, None).map_or_else(refused, |_| Outcome::Accepted)
}

/// An input of the localizer: poses, echo sets of every odd kind (empty, duplicated, beyond
/// the cap, clutter, negative or non-finite), odometry and σ from the extremes.
fn localizer_case(rng: &mut ChaCha8Rng) -> (Input, LoopClosureTruth) {
    let big = rng.random_bool(0.1);
    let poses = if big { rng.random_range(1..6) } else { rng.random_range(1..40) };
    let map = PipeMap::new(vec![0.0, 11.0, 24.5, 38.0, 52.0], vec![0.0, 2.0, 3.5, 0.0, 0.0]);
    let step = field(rng, 2.5, &[0.0, -2.5, 0.01, 40.0]);
    let x: Vec<f64> = (0..poses).map(|t| 0.5 + step * t as f64).collect();
    let echoes: Vec<Vec<f64>> = x
        .iter()
        .map(|&p| match rng.random_range(0..16) {
            0 => Vec::new(),
            1 => vec![field(rng, 5.0, &[0.0, 1e-300]); rng.random_range(1..60)],
            2 => (0..if big { 300 } else { 40 }).map(|_| rng.random::<f64>() * 75.0).collect(),
            3 if rng.random_bool(0.1) => vec![field(rng, f64::NAN, &[-1.0, f64::INFINITY, 1e300])],
            _ => map.expected(p, true).into_iter().map(|d| (d + 0.1 * (rng.random::<f64>() - 0.5)).abs()).collect(),
        })
        .collect();
    let mut amplitudes: Vec<Vec<f64>> = echoes.iter().map(|z| z.iter().map(|_| rng.random::<f64>()).collect()).collect();
    if let Some(a) = amplitudes.iter_mut().find(|a| !a.is_empty())
        && rng.random_bool(0.05)
    {
        a[0] = [f64::NAN, -1.0, 1e300, 0.0][rng.random_range(0..4)];
    }
    let mut odometry: Vec<f64> = x.windows(2).map(|w| w[1] - w[0] + 0.2 * (rng.random::<f64>() - 0.5)).collect();
    if !odometry.is_empty() && rng.random_bool(0.1) {
        let k = rng.random_range(0..odometry.len());
        odometry[k] = [1e20, 1e6, -1e6, f64::NAN, 0.0][rng.random_range(0..5)];
    }
    if rng.random_bool(0.03) {
        odometry.pop();
    }
    let input = Input {
        echoes,
        amplitudes,
        odometry,
        sigma_z_m: field(rng, 0.1, &[0.06, 1e-4, 0.0, 3.0, f64::NAN]),
        sigma_u_m: field(rng, 0.5, &[0.0, 2.0, 50.0, 1e300]),
        start_m: field(rng, 0.5, &[0.0, -3.0, 1e7]),
        end_m: field(rng, None, &[Some(x[x.len() - 1]), Some(f64::NAN)]),
        range_m: field(rng, 75.0, &[30.0, 1e-3, 0.0, 1e9]),
        start_reflector_m: field(rng, Some(0.0), &[None, Some(-5.0)]),
    };
    let truth = LoopClosureTruth { positions_m: x.clone(), features_m: map.positions_m.clone(), range_m: field(rng, 1.5, &[0.0, 100.0]) };
    (input, truth)
}
