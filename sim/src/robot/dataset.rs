//! Writing a simulated survey: survey.toml (what the robot knows), chirp.wav, rec_NNNN.wav,
//! truth.json (ground truth: poses, the route map and the arrivals that matter), optionally
//! arrivals.csv (every arrival, with `labels = "full"`) and the clean impulse responses
//! ir_NNNN.wav. truth.json is written without indentation: it is read by programs, and a
//! survey of thousands of poses would otherwise spend most of its bytes on spaces.
//!
//! Recordings are synthesized in parallel; each depends only on (seed, index), so the bytes
//! are the same whatever the thread count. All recordings share one recorder gain, chosen so
//! the loudest sample of the survey sits at 0.9 of full scale, as a real recorder's fixed
//! gain would. Files are written to temporary names and renamed; survey.toml, written last,
//! marks a complete dataset. The folder is claimed, replaced and cleaned by the rules of
//! [`localize::dataset::folder`]: one writer at a time, no foreign folder without `force`, an
//! old manifest removed before any recording is replaced, nothing deleted that was no
//! dataset's.

use super::chirp::chirp;
use super::measurements::{MeasurementRun, MeasurementSettings};
use super::recording::{Convolver, RawRecording, record};
use super::settings::{CheckedSurvey, Labels, SurveySettings};
use super::trajectory::{Trajectory, drive};
use crate::acoustics::settings::CheckedSynthesis;
use crate::acoustics::synthesizer::{ImpulseResponse, LEAD_SAMPLES, Synthesizer};
use crate::error::{ConfigError, Result, SimError};
use crate::network::{Network, Route};
use localize::dataset::echoes::{Echoes, RecordingEchoes};
use localize::dataset::folder::DatasetWriter;
use localize::dataset::survey::{ChirpInfo, RecordingEntry, Survey};
use localize::dataset::truth::{Arrival, Truth, TruthPose};
use localize::files::{SampleFormat, write_bytes_atomic, write_json_atomic, write_wav, write_wav_f32};
use rayon::prelude::*;
use std::path::Path;

/// What to write besides the dataset itself.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// Also write the clean impulse responses.
    pub write_ir: bool,
    /// Overwrite an existing dataset in the folder.
    pub force: bool,
}

/// Summary of a written dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetSummary {
    /// Number of recordings.
    pub recordings: usize,
    /// Mean SNR actually realised, in dB.
    pub mean_snr_db: f64,
    /// The recorder gain applied to every recording.
    pub recorder_gain: f64,
}

fn rec_name(i: usize) -> String {
    format!("rec_{i:04}.wav")
}

/// The name of pose `i` of a measurement-level dataset (no recording file).
fn pose_name(i: usize) -> String {
    format!("pose_{i:04}")
}

fn ir_name(i: usize) -> String {
    format!("ir_{i:04}.wav")
}

/// Claims `dir` for a new dataset (see [`localize::dataset::folder`]): refuses a file, a
/// folder being written by another run, and a non-empty folder unless `force`.
pub fn prepare_output(dir: &Path, force: bool) -> Result<DatasetWriter> {
    Ok(DatasetWriter::claim(dir, force)?)
}

fn survey_manifest(s: &SurveySettings, c: f64, route: &Route, traj: &Trajectory) -> Survey {
    let mut recordings = vec![RecordingEntry { file: rec_name(0), odometry_m: 0.0 }];
    recordings.extend(traj.odometry_m.iter().enumerate().map(|(i, &u)| RecordingEntry { file: rec_name(i + 1), odometry_m: u }));
    Survey {
        sample_rate_hz: s.sample_rate_hz,
        speed_of_sound_mps: c,
        chirp_file: "chirp.wav".into(),
        sigma_u_m: s.sigma_u_m,
        sigma_z_m: s.sigma_z_m,
        start_position_m: traj.positions_m[0],
        end_position_m: Some(traj.positions_m[traj.positions_m.len() - 1]),
        route_length_m: route.length_m,
        sensing_range_m: None,
        pipe_diameter_m: None,
        seed: Some(s.seed),
        chirp: Some(ChirpInfo {
            kind: format!("{:?}", s.chirp.kind).to_lowercase(),
            start_hz: s.chirp.start_hz,
            end_hz: s.chirp.end_hz,
            duration_s: s.chirp.duration_s,
        }),
        measurement_level: false,
        recordings,
    }
}

/// The route's bore for the front end's dispersion correction: the length-weighted harmonic
/// mean of its pipes' diameters (the excess delay per metre goes as 1/diameter, so this is
/// the diameter of a uniform route that delays an echo along it as much). None for a route
/// without length.
fn route_bore(net: &Network, route: &Route) -> Option<f64> {
    let per_diameter: f64 = route.legs.iter().map(|l| l.length_m / net.graph[l.pipe].diameter_m).sum();
    (per_diameter > 0.0).then(|| route.length_m / per_diameter)
}

/// A simulated survey held in memory: exactly the samples, manifest and truth that
/// [`SimulatedSurvey::write`] puts on disk (the recordings already scaled by the recorder gain
/// and rounded to 32-bit floats, as the WAVs hold them), so that work done in memory gives the
/// same numbers as work done from the files.
#[derive(Debug, Clone)]
pub struct SimulatedSurvey {
    /// What the robot knows (survey.toml).
    pub manifest: Survey,
    /// The emitted chirp (chirp.wav).
    pub chirp: Vec<f32>,
    /// The recordings (rec_NNNN.wav), in survey order.
    pub recordings: Vec<Vec<f32>>,
    /// The clean impulse responses, without direct sound (ir_NNNN.wav with `write_ir`).
    pub impulse_responses: Vec<Vec<f32>>,
    /// Ground truth (truth.json).
    pub truth: Truth,
    /// Every arrival of every pose (arrivals.csv), with `labels = "full"`.
    pub arrivals_full: Option<Vec<Vec<Arrival>>>,
    /// The survey's `max_label_bytes`.
    pub max_label_bytes: Option<u64>,
    /// How the recordings and the chirp are written (impulse responses are always f32: they
    /// are labels, not recordings).
    pub sample_format: SampleFormat,
    /// Realised SNR and recorder gain.
    pub summary: DatasetSummary,
}

impl SimulatedSurvey {
    /// The survey as the front end reads it from a folder (samples widened to f64).
    pub fn loaded(&self) -> localize::sensing::LoadedSurvey {
        let widen = |v: &[f32]| v.iter().map(|&x| f64::from(x)).collect::<Vec<f64>>();
        localize::sensing::LoadedSurvey {
            survey: self.manifest.clone(),
            chirp: widen(&self.chirp),
            recordings: self.manifest.recordings.iter().zip(&self.recordings).map(|(r, x)| (r.file.clone(), widen(x))).collect(),
        }
    }

    /// Writes the dataset into `dir` (claimed with `opts.force` as [`prepare_output`] does).
    pub fn write(&self, dir: &Path, opts: WriteOptions) -> Result<()> {
        self.write_claimed(prepare_output(dir, opts.force)?, opts)
    }

    /// Writes the dataset into a claimed folder: WAVs first (in parallel), then truth.json, and
    /// survey.toml last, which marks a complete dataset.
    pub fn write_claimed(&self, mut writer: DatasetWriter, opts: WriteOptions) -> Result<()> {
        self.check_finite()?;
        let (truth, arrivals) = self.label_files()?;
        let dir = writer.dir().to_path_buf();
        let n = self.recordings.len();
        let mut files = vec![self.manifest.chirp_file.clone(), "truth.json".to_string(), "survey.toml".to_string()];
        if arrivals.is_some() {
            files.push(ARRIVALS_FILE.to_string());
        }
        files.extend((0..n).map(rec_name));
        if opts.write_ir {
            files.extend((0..n).map(ir_name));
        }
        writer.announce(files)?;
        let fs = self.manifest.sample_rate_hz;
        write_wav(&dir.join(&self.manifest.chirp_file), &self.chirp, fs, self.sample_format)?;
        self.recordings
            .par_iter()
            .enumerate()
            .map(|(i, rec)| {
                write_wav(&dir.join(rec_name(i)), rec, fs, self.sample_format)?;
                if opts.write_ir {
                    write_wav_f32(&dir.join(ir_name(i)), &self.impulse_responses[i], fs)?;
                }
                Ok(())
            })
            .collect::<Result<Vec<()>>>()?;
        writer.remove_replaced()?;
        if let Some(csv) = &arrivals {
            write_bytes_atomic(&dir.join(ARRIVALS_FILE), csv)?;
        }
        write_bytes_atomic(&dir.join("truth.json"), &truth)?;
        write_bytes_atomic(&dir.join("survey.toml"), self.manifest.to_toml().as_bytes())?;
        Ok(())
    }

    /// The bytes of truth.json and arrivals.csv, refused when together they exceed
    /// `max_label_bytes` (before anything is written).
    fn label_files(&self) -> Result<(Vec<u8>, Option<Vec<u8>>)> {
        let truth = serde_json::to_vec(&self.truth).map_err(|e| SimError::Request(format!("truth.json: {e}")))?;
        let arrivals = self.arrivals_full.as_ref().map(|all| arrivals_csv(&self.truth, all)).transpose()?;
        let total = truth.len() + arrivals.as_ref().map_or(0, Vec::len);
        if let Some(max) = self.max_label_bytes
            && total as u64 > max
        {
            return Err(SimError::Request(format!(
                "the labels would take {total} bytes (truth.json {}{}), more than max_label_bytes = {max}; raise it, raise label_floor, or record fewer poses",
                truth.len(),
                arrivals.as_ref().map(|a| format!(", {ARRIVALS_FILE} {}", a.len())).unwrap_or_default()
            )));
        }
        Ok((truth, arrivals))
    }

    /// Refuses recordings, impulse responses or labels that are not finite numbers (settings
    /// that overflow: an SNR of −1e308 dB, a direct coupling of 1e300), before anything is
    /// written.
    fn check_finite(&self) -> Result<()> {
        let bad = |what: String| -> SimError {
            SimError::Request(format!(
                "{what} is not a finite number; the survey settings overflow (check snr_db, direct_coupling, hum_db and chirp.amplitude) or the layout's pipe sizes do (diameter_m, length_m)"
            ))
        };
        for (i, r) in self.recordings.iter().enumerate() {
            if let Some(k) = r.iter().position(|v| !v.is_finite()) {
                return Err(bad(format!("sample {k} of {}", rec_name(i))));
            }
        }
        for (i, r) in self.impulse_responses.iter().enumerate() {
            if let Some(k) = r.iter().position(|v| !v.is_finite()) {
                return Err(bad(format!("sample {k} of impulse response {}", ir_name(i))));
            }
        }
        for p in &self.truth.poses {
            if !p.x_m.is_finite() {
                return Err(bad(format!("the position of {}", p.recording)));
            }
            if let Some(a) = p.arrivals.iter().find(|a| !(a.delay_s.is_finite() && a.amplitude.is_finite())) {
                return Err(bad(format!("an arrival of {} (path {:?})", p.recording, a.path)));
            }
        }
        Ok(())
    }
}

/// The poses of one simulated survey, each as the echo response at its position and its
/// recording: the loop shared by the dataset writer and the studies.
pub struct PoseRun<'a> {
    /// The true trajectory.
    pub trajectory: Trajectory,
    /// The emitted chirp.
    pub chirp: Vec<f64>,
    synth: Synthesizer<'a>,
    conv: Convolver,
    settings: &'a CheckedSurvey,
}

impl<'a> PoseRun<'a> {
    /// Drives the trajectory of the checked survey `s` along `route` and prepares the synthesis
    /// of its recordings (impulse responses as long as the recording after the chirp, at the
    /// survey's sample rate). `s` must have been checked for this route's length.
    pub fn new(net: &'a Network, route: Route, synthesis: CheckedSynthesis, s: &'a CheckedSurvey) -> Result<Self> {
        if (s.route_length_m() - route.length_m).abs() > 1e-9 * route.length_m.max(1.0) {
            return Err(ConfigError::new(
                &net.source,
                "survey",
                "route",
                format!("the settings were checked for a route of {} m, not this one of {} m", s.route_length_m(), route.length_m),
            )
            .into());
        }
        let trajectory = drive(s, route.length_m);
        let synthesis = synthesis.for_survey(s.sample_rate_hz, s.recording_s - s.chirp.duration_s);
        let synth = Synthesizer::new(net, route, synthesis);
        let chirp = chirp(&s.chirp, s.sample_rate_hz);
        let conv = Convolver::new(&chirp, synth.n_samples() + LEAD_SAMPLES + 1);
        Ok(Self { trajectory, chirp, synth, conv, settings: s })
    }

    /// `each(index, impulse response, recording)` for every pose, in parallel, results in pose
    /// order. Each recording depends only on (seed, index), so the result is the same whatever
    /// the thread count.
    pub fn map<T: Send>(&self, each: impl Fn(usize, ImpulseResponse, RawRecording) -> Result<T> + Sync) -> Result<Vec<T>> {
        self.trajectory
            .positions_m
            .par_iter()
            .enumerate()
            .map(|(i, &x)| {
                let ir = self.synth.impulse_response(x)?;
                let rec = record(&self.conv, &ir.samples, LEAD_SAMPLES, self.settings, i);
                each(i, ir, rec)
            })
            .collect()
    }
}

/// Simulates a survey of `route` in memory. `progress(done)` is called as recordings complete
/// (from worker threads). Each recording depends only on (seed, index), so the result is the
/// same whatever the thread count.
pub fn simulate_survey(
    net: &Network,
    route: Route,
    synthesis: CheckedSynthesis,
    s: &SurveySettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SimulatedSurvey> {
    let s = s.check(route.length_m, &net.source, &net.limits)?;
    simulate_checked(net, route, synthesis, &s, progress)
}

/// [`simulate_survey`] with settings already checked for `route`.
fn simulate_checked(
    net: &Network,
    route: Route,
    synthesis: CheckedSynthesis,
    s: &CheckedSurvey,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SimulatedSurvey> {
    let map = route.map(net);
    let run = PoseRun::new(net, route.clone(), synthesis, s)?;
    let traj = &run.trajectory;
    let mut manifest = survey_manifest(s, net.medium.speed_of_sound_mps, &route, traj);
    manifest.pipe_diameter_m = route_bore(net, &route);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results = run.map(|_, ir, rec| {
        progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
        Ok((ir, rec))
    })?;
    let emitted = &run.chirp;
    let peak = results.iter().flat_map(|(_, r)| r.samples.iter()).fold(0.0_f64, |m, v| m.max(v.abs()));
    let gain = if peak > 0.0 { 0.9 / peak } else { 1.0 };
    let mean_snr_db =
        results.iter().map(|(_, r)| 10.0 * (r.signal_power / r.noise_power.max(1e-300)).log10()).sum::<f64>() / results.len() as f64;
    let recordings = results.iter().map(|(_, r)| r.samples.iter().map(|&v| (v * gain) as f32).collect()).collect();
    let impulse_responses = results.iter().map(|(ir, _)| ir.folded(0.0).iter().map(|&v| v as f32).collect()).collect();
    let arrivals_full = (s.labels == Labels::Full).then(|| results.iter().map(|(ir, _)| ir.arrivals.clone()).collect());
    let truth = Truth {
        route_length_m: map.route_length_m,
        map: map.pipe_map(),
        minor_reflectors_m: map.minor_m.clone(),
        poses: results
            .into_iter()
            .enumerate()
            .map(|(i, (ir, _))| {
                let faint_m = localize::scoring::faint_echoes(&ir.arrivals, s.label_floor, localize::scoring::ScoreSettings::default())
                    .into_iter()
                    .map(|d| (d * 1000.0).round() / 1000.0)
                    .collect();
                TruthPose {
                    recording: rec_name(i),
                    x_m: ir.position_m,
                    arrivals: ir.arrivals.into_iter().filter(|a| a.is_listed(s.label_floor)).collect(),
                    faint_m,
                }
            })
            .collect(),
        seed: s.seed,
        label_floor: s.label_floor,
    };
    Ok(SimulatedSurvey {
        manifest,
        chirp: emitted.iter().map(|&v| v as f32).collect(),
        recordings,
        impulse_responses,
        truth,
        arrivals_full,
        max_label_bytes: s.max_label_bytes,
        sample_format: s.sample_format,
        summary: DatasetSummary { recordings: traj.positions_m.len(), mean_snr_db, recorder_gain: gain },
    })
}

/// Simulates a survey of `route` and writes it to `dir`: the folder is claimed first (so a
/// refusal costs no simulation, and no other run can write into it meanwhile), then
/// [`simulate_survey`], then [`SimulatedSurvey::write_claimed`].
pub fn write_dataset(
    net: &Network,
    route: Route,
    synthesis: CheckedSynthesis,
    s: &SurveySettings,
    dir: &Path,
    opts: WriteOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<DatasetSummary> {
    let s = s.check(route.length_m, &net.source, &net.limits)?;
    let writer = prepare_output(dir, opts.force)?;
    let survey = simulate_checked(net, route, synthesis, &s, progress)?;
    survey.write_claimed(writer, opts)?;
    Ok(survey.summary)
}

/// Writes a measurement-level dataset: survey.toml (no WAVs), echoes.json and truth.json
/// (its arrivals are empty: there is no acoustics at this level). `ms` are the settings the run
/// was made with; its σu and σz go into survey.toml.
pub fn write_measurements(
    run: &MeasurementRun,
    route_length_m: f64,
    c: f64,
    ms: &MeasurementSettings,
    seed: u64,
    dir: &Path,
    force: bool,
) -> Result<()> {
    let mut writer = prepare_output(dir, force)?;
    let s = SurveySettings { sigma_u_m: ms.sigma_u_m, sigma_z_m: ms.sigma_z_m, seed, ..SurveySettings::default() };
    let route_stub = Route { legs: Vec::new(), nodes: Vec::new(), length_m: route_length_m };
    let mut manifest = survey_manifest(&s, c, &route_stub, &run.trajectory);
    // Poses, not files: nothing in the manifest names a file that does not exist.
    manifest.chirp = None;
    manifest.chirp_file = String::new();
    manifest.measurement_level = true;
    for (i, r) in manifest.recordings.iter_mut().enumerate() {
        r.file = pose_name(i);
    }
    manifest.sensing_range_m = Some(ms.max_range_m.unwrap_or(route_length_m));
    let echoes = Echoes {
        speed_of_sound_mps: c,
        recordings: run
            .echoes
            .iter()
            .enumerate()
            .map(|(i, z)| RecordingEchoes { file: pose_name(i), distances_m: z.clone(), amplitudes: vec![1.0; z.len()] })
            .collect(),
    };
    let truth = Truth {
        route_length_m,
        map: run.map.clone(),
        // The measurement model knows no weak reflectors.
        minor_reflectors_m: Vec::new(),
        poses: run
            .trajectory
            .positions_m
            .iter()
            .enumerate()
            .map(|(i, &x)| TruthPose { recording: pose_name(i), x_m: x, arrivals: Vec::new(), faint_m: Vec::new() })
            .collect(),
        seed,
        label_floor: 0.0,
    };
    writer.announce(["echoes.json", "echoes.csv", "truth.json", "survey.toml"].map(String::from))?;
    writer.remove_replaced()?;
    echoes.write(&dir.join("echoes.json"))?;
    write_json_atomic(&dir.join("truth.json"), &truth)?;
    write_bytes_atomic(&dir.join("survey.toml"), manifest.to_toml().as_bytes())?;
    Ok(())
}

/// The optional table of every arrival.
pub const ARRIVALS_FILE: &str = "arrivals.csv";

/// The columns of arrivals.csv.
pub const ARRIVALS_COLUMNS: [&str; 11] =
    ["pose", "recording", "x_m", "delay_s", "distance_m", "amplitude", "order", "kind", "static", "multiplicity", "path"];

/// One row of arrivals.csv.
#[derive(serde::Serialize)]
struct ArrivalRow<'a> {
    pose: usize,
    recording: &'a str,
    x_m: f64,
    delay_s: f64,
    distance_m: f64,
    amplitude: f64,
    order: u32,
    kind: localize::dataset::truth::ArrivalKind,
    #[serde(rename = "static")]
    is_static: bool,
    multiplicity: u32,
    /// The reflectors' ids, separated by spaces.
    path: String,
}

/// arrivals.csv: one row per arrival of every pose (pandas: `pd.read_csv("arrivals.csv")`).
fn arrivals_csv(truth: &Truth, all: &[Vec<Arrival>]) -> Result<Vec<u8>> {
    let rows = truth.poses.iter().zip(all).enumerate().flat_map(|(t, (pose, arrivals))| {
        arrivals.iter().map(move |a| ArrivalRow {
            pose: t,
            recording: &pose.recording,
            x_m: pose.x_m,
            delay_s: a.delay_s,
            distance_m: a.distance_m,
            amplitude: a.amplitude,
            order: a.order,
            kind: a.kind,
            is_static: a.is_static,
            multiplicity: a.multiplicity,
            path: a.path.iter().map(|p| p.as_ref()).collect::<Vec<&str>>().join(" "),
        })
    });
    Ok(localize::files::csv_bytes(Path::new(ARRIVALS_FILE), &ARRIVALS_COLUMNS, rows)?)
}
