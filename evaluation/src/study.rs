//! The detection studies: precision and recall of the front end on one layout's surveys as one
//! setting changes — the trends of the paper's Fig. 4.
//!
//! * [`sensing`]: against sensing duration and SNR (Fig. 4(b), 4(f)). Duration study: the
//!   background noise has a fixed power (set so that a 1 s chirp in a 1.5 s recording has the
//!   reference SNR); a shorter chirp carries less energy, so its recording's SNR falls as
//!   10·log10 of its share of signal power. SNR study: a 1 s chirp at SNRs from clean (60 dB)
//!   down to −26 dB.
//! * [`sensor_position`]: against the sensor's radial position r/a (Fig. 4(d)). Off the axis
//!   the sensor excites the (1,1) mode above its cut-on (1340 Hz in the lab's 150 mm pipe;
//!   `sim::acoustics::sensor_mode`). Each position is scored twice: with the front end's band
//!   reaching the chirp's top frequency (higher-frequency echoes included, the paper's light
//!   bars) and with the default band, whose upper edge lies below cut-on (the low-pass filter,
//!   the dark bars). The survey SNR is the layout's.
//!
//! Every setting scores all recordings of one survey.

use localize::scoring::{BLANK_MARGIN_M, Score, ScoreSettings, score};
use localize::sensing::{CheckedFrontEnd, FrontEnd, FrontEndSettings, RANGE_MARGIN_M};
use sim::acoustics::settings::{CheckedSynthesis, SynthesisSettings};
use sim::network::Network;
use sim::robot::dataset::PoseRun;
use sim::robot::settings::{ChirpSettings, SurveySettings};
use sim::scenario::Scenario;

/// The front end's view of one recording: its envelope over ξ and its detections.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// Envelope samples, one per sample of the impulse response.
    pub envelope: Vec<f64>,
    /// ξ of envelope sample n is n·`metres_per_sample`.
    pub metres_per_sample: f64,
    /// Detected echo distances, m.
    pub detections: Vec<f64>,
}

/// Scores the detections of one simulated survey of `net` with synthesis settings `synthesis`
/// and front-end settings `front_end`; also returns the middle recording's trace.
pub fn score_setting(
    net: &Network,
    s: &SurveySettings,
    synthesis: &CheckedSynthesis,
    front_end: &CheckedFrontEnd,
) -> Result<(Score, Trace), String> {
    let route = net.default_route().map_err(|e| e.to_string())?;
    let route_length_m = route.length_m;
    let s = &s.check(route_length_m, &net.source, &net.limits).map_err(|e| e.to_string())?;
    let run = PoseRun::new(net, route, synthesis.clone(), s).map_err(|e| e.to_string())?;
    let n = (s.recording_s * s.sample_rate_hz as f64).round() as usize;
    let c = net.medium.speed_of_sound_mps;
    let fe = FrontEnd::new(front_end.clone(), &run.chirp, n, s.sample_rate_hz as f64, c, route_length_m).map_err(|e| e.to_string())?;
    let middle = run.trajectory.positions_m.len() / 2;
    // Per pose: detections, true arrivals, and the envelope of the middle pose.
    let per_pose = run
        .map(|i, ir, rec| {
            let processed = fe.process("r", &rec.samples);
            Ok((processed.echoes.distances_m, ir.arrivals, (i == middle).then_some(processed.envelope)))
        })
        .map_err(|e| e.to_string())?;
    let mut total = Score::default();
    let mut trace = Trace { metres_per_sample: c / (2.0 * s.sample_rate_hz as f64), ..Trace::default() };
    for (det, arr, env) in per_pose {
        let blank_m = front_end.blank_m + BLANK_MARGIN_M;
        total.add(score(&det, &arr, &[], ScoreSettings::default(), blank_m, route_length_m + RANGE_MARGIN_M, 0.0));
        if let Some(e) = env {
            trace.envelope = e;
            trace.detections = det;
        }
    }
    Ok((total, trace))
}

/// Radial positions r/a of the sensor-position study.
pub const RADIAL_POSITIONS: [f64; 7] = [0.0, 0.15, 0.35, 0.5, 0.65, 0.8, 0.95];

/// One radial position of the sensor-position study.
#[derive(Debug, Clone)]
pub struct SensorPositionRow {
    /// r/a.
    pub radius_ratio: f64,
    /// Scored with the band reaching the chirp's top.
    pub wide: Score,
    /// Scored with the default band, below the (1,1) mode's cut-on.
    pub low_passed: Score,
    /// The middle recording, wide band.
    pub wide_trace: Trace,
    /// The middle recording, low-passed.
    pub low_passed_trace: Trace,
}

/// The sensor-position study.
#[derive(Debug, Clone)]
pub struct SensorPosition {
    /// Top of the wide band, Hz.
    pub wide_top_hz: f64,
    /// Top of the low-passed band, Hz.
    pub low_passed_top_hz: f64,
    /// One row per radial position.
    pub rows: Vec<SensorPositionRow>,
}

impl SensorPosition {
    /// The table as CSV: two rows per position, one per band.
    pub fn csv(&self) -> String {
        let (hi, lo) = (self.wide_top_hz, self.low_passed_top_hz);
        let mut csv = String::from("radius_ratio,band_top_hz,precision,recall\n");
        for r in &self.rows {
            let (rho, w, f) = (r.radius_ratio, &r.wide, &r.low_passed);
            csv.push_str(&format!(
                "{rho},{hi},{:.4},{:.4}\n{rho},{lo},{:.4},{:.4}\n",
                w.precision(),
                w.recall(),
                f.precision(),
                f.recall()
            ));
        }
        csv
    }
}

/// Runs the sensor-position study on `sc` with survey settings `base`, calling `progress` after
/// each of the 2 × [`RADIAL_POSITIONS`] scorings.
pub fn sensor_position(sc: &Scenario, base: &SurveySettings, progress: &dyn Fn()) -> Result<SensorPosition, String> {
    let low_pass = FrontEndSettings { band_order: 8, ..FrontEndSettings::default() };
    let top_hz = base.chirp.end_hz.min(0.45 * base.sample_rate_hz as f64);
    let wide = FrontEndSettings { band_hz: (low_pass.band_hz.0, top_hz), ..low_pass.clone() }.check().map_err(|e| e.to_string())?;
    let low_pass = low_pass.check().map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for &rho in &RADIAL_POSITIONS {
        let synthesis = SynthesisSettings { sensor_radius_ratio: rho, ..sc.synthesis.clone().into_inner() }
            .check(&sc.network.source)
            .map_err(|e| e.to_string())?;
        let (w, wide_trace) = score_setting(&sc.network, base, &synthesis, &wide)?;
        progress();
        let (f, low_passed_trace) = score_setting(&sc.network, base, &synthesis, &low_pass)?;
        progress();
        rows.push(SensorPositionRow { radius_ratio: rho, wide: w, low_passed: f, wide_trace, low_passed_trace });
    }
    Ok(SensorPosition { wide_top_hz: wide.band_hz.1, low_passed_top_hz: low_pass.band_hz.1, rows })
}

/// Chirp durations of the duration study, s.
pub const DURATIONS_S: [f64; 10] = [0.01, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0];
/// SNRs of the noise study, dB.
pub const SNRS_DB: [f64; 8] = [60.0, 20.0, 10.0, 0.0, -6.0, -12.0, -18.0, -26.0];
/// The listening time after the chirp in the duration study, s.
const ECHO_S: f64 = 0.5;

/// Which sweep of the sensing study a row belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensingSweep {
    /// The chirp's duration.
    Duration,
    /// The background noise.
    Snr,
}

impl SensingSweep {
    /// Its name in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            SensingSweep::Duration => "duration_s",
            SensingSweep::Snr => "snr_db",
        }
    }
}

/// One setting of the sensing study.
#[derive(Debug, Clone)]
pub struct SensingRow {
    /// The sweep.
    pub sweep: SensingSweep,
    /// The swept value (s or dB).
    pub value: f64,
    /// The recordings' SNR, dB.
    pub snr_db: f64,
    /// Precision and recall.
    pub score: Score,
}

/// The sensing study's rows as CSV.
pub fn sensing_csv(rows: &[SensingRow]) -> String {
    let mut csv = String::from("study,value,snr_db,precision,recall\n");
    for r in rows {
        csv.push_str(&format!("{},{},{:.2},{:.4},{:.4}\n", r.sweep.name(), r.value, r.snr_db, r.score.precision(), r.score.recall()));
    }
    csv
}

/// Runs the sensing study on `sc` with survey settings `base`; `reference_snr_db` is the SNR
/// of the 1 s chirp of the duration study. Calls `progress` after each setting.
pub fn sensing(sc: &Scenario, base: &SurveySettings, reference_snr_db: f64, progress: &dyn Fn()) -> Result<Vec<SensingRow>, String> {
    if !reference_snr_db.is_finite() {
        return Err("the reference SNR must be a number of dB".into());
    }
    let fe = CheckedFrontEnd::default();
    let mut rows = Vec::new();
    for &d in &DURATIONS_S {
        let share = (d / (d + ECHO_S)) / (1.0 / (1.0 + ECHO_S));
        let snr = reference_snr_db + 10.0 * share.log10();
        let s = SurveySettings {
            recording_s: d + ECHO_S,
            snr_db: snr,
            chirp: ChirpSettings { duration_s: d, fade_s: (0.01f64).min(d / 4.0), ..base.chirp.clone() },
            ..base.clone()
        };
        rows.push(SensingRow {
            sweep: SensingSweep::Duration,
            value: d,
            snr_db: snr,
            score: score_setting(&sc.network, &s, &sc.synthesis, &fe)?.0,
        });
        progress();
    }
    for &snr in &SNRS_DB {
        let s = SurveySettings { snr_db: snr, ..base.clone() };
        rows.push(SensingRow {
            sweep: SensingSweep::Snr,
            value: snr,
            snr_db: snr,
            score: score_setting(&sc.network, &s, &sc.synthesis, &fe)?.0,
        });
        progress();
    }
    Ok(rows)
}
