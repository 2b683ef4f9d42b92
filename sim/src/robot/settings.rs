//! Survey settings: how the virtual robot drives and records. A `[survey]` table in a layout,
//! or a separate TOML file (`echopipe simulate --survey FILE`) whose `[survey]` table takes
//! precedence. Every field is optional; defaults below.

use crate::error::{ConfigError, Result, SimError};
use crate::limits::{Limits, num};
use localize::files::SampleFormat;
use serde::{Deserialize, Serialize};

/// Largest level in dB a setting may take (`snr_db`, `hum_db`): 10^30 in power, far beyond
/// any recorder, and well inside the range of a double.
pub const MAX_LEVEL_DB: f64 = 300.0;

/// Most hum harmonics: the hum costs one sine per harmonic and sample, and harmonics fall as
/// 1/k, so beyond a hundred they add nothing audible (the 100th is 40 dB below the first).
pub const MAX_HUM_HARMONICS: u32 = 100;

/// Largest direct speaker-to-microphone coupling, relative to the free-field unit pulse.
pub const MAX_DIRECT_COUPLING: f64 = 1000.0;

/// Chirp sweep law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepKind {
    /// Linear frequency sweep (flat spectrum, plain matched filter).
    Linear,
    /// Exponential sweep (Farina): −3 dB/octave, harmonics separable.
    Exponential,
}

/// Background noise colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseColour {
    /// Flat spectrum.
    White,
    /// Power ∝ 1/f.
    Pink,
    /// Power ∝ 1/f².
    Brown,
}

/// The chirp.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChirpSettings {
    /// Sweep law (default linear).
    pub kind: SweepKind,
    /// Start frequency in Hz (default 100).
    pub start_hz: f64,
    /// End frequency in Hz (default 2000).
    pub end_hz: f64,
    /// Duration in s (default 1.0, as in the paper's experiments).
    pub duration_s: f64,
    /// Peak amplitude, full scale 1 (default 0.5).
    pub amplitude: f64,
    /// Raised-cosine fade in and out in s (default 0.01).
    pub fade_s: f64,
}

impl Default for ChirpSettings {
    fn default() -> Self {
        Self { kind: SweepKind::Linear, start_hz: 100.0, end_hz: 2000.0, duration_s: 1.0, amplitude: 0.5, fade_s: 0.01 }
    }
}

/// How much of the impulse responses' labelling a dataset keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Labels {
    /// `truth.json` with the arrivals that matter (see [`SurveySettings::label_floor`]).
    #[default]
    Compact,
    /// Also `arrivals.csv`: every arrival of every pose, one row each.
    Full,
}

/// All survey settings.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurveySettings {
    /// Nominal distance between recordings in m (default 2.0, the paper's lab survey).
    pub step_m: f64,
    /// Standard deviation of the true step around `step_m`, in m (default 0.2).
    pub step_jitter_m: f64,
    /// First recording this far from the route's start, in m (default 0.5).
    pub start_offset_m: f64,
    /// Last recording at most this far from the route's end, in m (default 0.5).
    pub end_offset_m: f64,
    /// Odometry noise σu per step in m: u_t = true step + N(0, σu²) (default 0.1).
    pub sigma_u_m: f64,
    /// Echo-distance uncertainty σz written for the localizer, in m (default 0.1, the paper's).
    pub sigma_z_m: f64,
    /// Sample rate in Hz (default 16000).
    pub sample_rate_hz: u32,
    /// Recording length in s (default 1.5: a 1 s chirp and 0.5 s of echoes).
    pub recording_s: f64,
    /// Background-noise SNR in dB, 10·log10(P_signal/P_noise) over the recording (default 20).
    pub snr_db: f64,
    /// Background-noise colour (default white).
    pub noise: NoiseColour,
    /// Robot self-noise (motor hum) fundamental in Hz (default 120).
    pub hum_hz: f64,
    /// Number of hum harmonics including the fundamental (default 3; 0 turns it off).
    pub hum_harmonics: u32,
    /// Hum power relative to the signal power, in dB (default −30).
    pub hum_db: f64,
    /// Gain of the direct speaker-to-microphone sound (default 1: the free-field unit pulse).
    pub direct_coupling: f64,
    /// Seed of every random draw (default 1).
    pub seed: u64,
    /// `truth.json` lists every first-order arrival (the features and lateral ends heard) and
    /// every other arrival at least this strong, relative to the direct sound (default 0.015,
    /// −36 dB: below what scoring looks at, which counts echoes down to a tenth of the
    /// strongest, about 0.1, and excuses detections near echoes down to a fiftieth, about
    /// 0.019; it keeps the label files of every shipped layout under a quarter of its WAV
    /// bytes).
    pub label_floor: f64,
    /// `compact` (default) or `full` (also `arrivals.csv` with every arrival).
    pub labels: Labels,
    /// Refuse a survey whose label files would exceed this many bytes (default: no limit).
    pub max_label_bytes: Option<u64>,
    /// How the recordings and the chirp are stored: `f32` (default), `pcm16` or `pcm24`.
    pub sample_format: SampleFormat,
    /// The chirp.
    pub chirp: ChirpSettings,
}

impl Default for SurveySettings {
    fn default() -> Self {
        Self {
            step_m: 2.0,
            step_jitter_m: 0.2,
            start_offset_m: 0.5,
            end_offset_m: 0.5,
            sigma_u_m: 0.1,
            sigma_z_m: 0.1,
            sample_rate_hz: 16_000,
            recording_s: 1.5,
            snr_db: 20.0,
            noise: NoiseColour::White,
            hum_hz: 120.0,
            hum_harmonics: 3,
            hum_db: -30.0,
            direct_coupling: 1.0,
            seed: 1,
            label_floor: 0.015,
            labels: Labels::Compact,
            sample_format: SampleFormat::F32,
            max_label_bytes: None,
            chirp: ChirpSettings::default(),
        }
    }
}

impl SurveySettings {
    /// Reads the settings from a `[survey]` table (`file` names it in errors).
    pub fn from_table(table: Option<&toml::Table>, file: &str) -> Result<Self> {
        crate::network::layout::read_table(table, file, "survey")
    }

    /// Reads a separate survey file (a `[survey]` table, or the fields at top level).
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        let text = localize::files::read_text(path)?;
        let file = path.display().to_string();
        let mut t: toml::Table = toml::from_str(&text).map_err(|e| SimError::Parse { file: file.clone(), message: e.to_string() })?;
        let table = match t.remove("survey") {
            Some(toml::Value::Table(s)) => s,
            _ => t,
        };
        Self::from_table(Some(&table), &file)
    }

    /// The number of recordings the settings imply on a route of `route_length_m`: the span
    /// over the nominal step, plus the first and the last.
    pub fn implied_recordings(&self, route_length_m: f64) -> f64 {
        ((route_length_m - self.start_offset_m - self.end_offset_m) / self.step_m).floor() + 2.0
    }

    /// Samples of one recording.
    pub fn samples_per_recording(&self) -> f64 {
        (self.recording_s * self.sample_rate_hz as f64).round()
    }

    /// Checks every field against the route length and the sizes they imply against `limits`;
    /// errors name `file` (where the settings were read) and the field. The only way to the
    /// [`CheckedSurvey`] a survey is simulated from.
    pub fn check(&self, route_length_m: f64, file: &str, limits: &Limits) -> Result<CheckedSurvey> {
        let e = |f: &str, m: String| -> SimError { ConfigError::new(file, "survey", f, m).into() };
        let finite_nonneg = |v: f64, f: &str| {
            if v.is_finite() && v >= 0.0 { Ok(()) } else { Err(e(f, format!("must be a number ≥ 0, got {v}"))) }
        };
        if !(self.step_m.is_finite() && self.step_m > 0.0) {
            return Err(e("step_m", format!("must be a positive number of m, got {}", self.step_m)));
        }
        finite_nonneg(self.step_jitter_m, "step_jitter_m")?;
        finite_nonneg(self.label_floor, "label_floor")?;
        finite_nonneg(self.start_offset_m, "start_offset_m")?;
        finite_nonneg(self.end_offset_m, "end_offset_m")?;
        finite_nonneg(self.sigma_u_m, "sigma_u_m")?;
        if !(self.sigma_z_m.is_finite() && self.sigma_z_m > 0.0) {
            return Err(e("sigma_z_m", format!("must be a positive number of m, got {}", self.sigma_z_m)));
        }
        if !(route_length_m.is_finite() && route_length_m > 0.0) {
            return Err(SimError::Request(format!("the route length must be a positive number of m, got {route_length_m}")));
        }
        let span = route_length_m - self.start_offset_m - self.end_offset_m;
        if !(span > 0.0) {
            return Err(e(
                "start_offset_m",
                format!("the offsets ({} m + {} m) leave nothing of the {route_length_m} m route", self.start_offset_m, self.end_offset_m),
            ));
        }
        if !(self.step_m <= span) {
            return Err(e(
                "step_m",
                format!("a step of {} m is longer than the {span:.2} m the robot can drive on this route", self.step_m),
            ));
        }
        if !(1000..=384_000).contains(&self.sample_rate_hz) {
            return Err(e("sample_rate_hz", format!("must lie in 1000..=384000 Hz, got {}", self.sample_rate_hz)));
        }
        let nyq = self.sample_rate_hz as f64 / 2.0;
        let c = &self.chirp;
        if !(c.start_hz.is_finite() && c.start_hz > 0.0 && c.start_hz < nyq) {
            return Err(e("chirp.start_hz", format!("must lie in (0, {nyq}) Hz (below Nyquist), got {}", c.start_hz)));
        }
        if !(c.end_hz.is_finite() && c.end_hz > 0.0 && c.end_hz < nyq) {
            return Err(e(
                "chirp.end_hz",
                format!("must lie in (0, {nyq}) Hz (below Nyquist at {} Hz sampling), got {}", self.sample_rate_hz, c.end_hz),
            ));
        }
        if c.kind == SweepKind::Exponential && c.start_hz == c.end_hz {
            return Err(e("chirp.end_hz", "an exponential sweep needs different start and end frequencies".into()));
        }
        if !(c.duration_s.is_finite() && c.duration_s > 0.0) {
            return Err(e("chirp.duration_s", format!("must be a positive number of s, got {}", c.duration_s)));
        }
        if !(c.amplitude.is_finite() && c.amplitude > 0.0 && c.amplitude <= 1.0) {
            return Err(e("chirp.amplitude", format!("must lie in (0, 1], got {}", c.amplitude)));
        }
        if !(c.fade_s.is_finite() && c.fade_s >= 0.0 && 2.0 * c.fade_s <= c.duration_s) {
            return Err(e("chirp.fade_s", format!("must lie in [0, duration_s/2], got {}", c.fade_s)));
        }
        if !(self.recording_s.is_finite() && self.recording_s > c.duration_s) {
            return Err(e(
                "recording_s",
                format!("the recording ({} s) must be longer than the chirp ({} s)", self.recording_s, c.duration_s),
            ));
        }
        // Levels beyond ±MAX_LEVEL_DB overflow the power ratios (10^(dB/10)) into infinities.
        if !(self.snr_db.is_finite() && self.snr_db.abs() <= MAX_LEVEL_DB) {
            return Err(e("snr_db", format!("must be a number of dB in [−{MAX_LEVEL_DB}, {MAX_LEVEL_DB}], got {}", num(self.snr_db))));
        }
        if !(self.hum_hz.is_finite() && self.hum_hz > 0.0) {
            return Err(e("hum_hz", format!("must be a positive number of Hz, got {}", self.hum_hz)));
        }
        if !(self.hum_db.is_finite() && self.hum_db.abs() <= MAX_LEVEL_DB) {
            return Err(e("hum_db", format!("must be a number of dB in [−{MAX_LEVEL_DB}, {MAX_LEVEL_DB}], got {}", num(self.hum_db))));
        }
        if self.hum_harmonics > MAX_HUM_HARMONICS {
            return Err(e("hum_harmonics", format!("{} harmonics asked for; at most {MAX_HUM_HARMONICS}", self.hum_harmonics)));
        }
        if self.hum_harmonics > 0 && self.hum_hz * self.hum_harmonics as f64 >= nyq {
            return Err(e(
                "hum_harmonics",
                format!(
                    "{} harmonics of {} Hz reach {} Hz, above Nyquist ({nyq} Hz); at most {} fit",
                    self.hum_harmonics,
                    self.hum_hz,
                    self.hum_hz * self.hum_harmonics as f64,
                    ((nyq / self.hum_hz).ceil() as u64).saturating_sub(1)
                ),
            ));
        }
        if !(self.direct_coupling.is_finite() && (0.0..=MAX_DIRECT_COUPLING).contains(&self.direct_coupling)) {
            return Err(e(
                "direct_coupling",
                format!("must lie in [0, {MAX_DIRECT_COUPLING}] (1 is the free-field pulse), got {}", num(self.direct_coupling)),
            ));
        }
        let samples = self.samples_per_recording();
        if !(samples <= limits.max_samples_per_recording as f64) {
            return Err(crate::limits::exceeded(
                file,
                "survey",
                "recording_s",
                format!("{} s at {} Hz is {samples:.0} samples per recording", self.recording_s, self.sample_rate_hz),
                limits.max_samples_per_recording,
                "record less, or raise [limits] max_samples_per_recording in the layout",
            )
            .into());
        }
        let recordings = self.implied_recordings(route_length_m);
        if !(recordings <= limits.max_recordings as f64) {
            return Err(crate::limits::exceeded(
                file,
                "survey",
                "step_m",
                format!("a step of {} m over the {span:.2} m the robot drives makes {recordings:.0} recordings", self.step_m),
                limits.max_recordings,
                "take a longer step, or raise the limit with --max-recordings or [limits] max_recordings in the layout",
            )
            .into());
        }
        if !(recordings * samples <= limits.max_survey_samples as f64) {
            return Err(crate::limits::exceeded(
                file,
                "survey",
                "recording_s",
                format!("{recordings:.0} recordings of {samples:.0} samples are {:.0} samples in all", recordings * samples),
                limits.max_survey_samples,
                "record less, take longer steps, or raise [limits] max_survey_samples in the layout",
            )
            .into());
        }
        Ok(CheckedSurvey { settings: self.clone(), route_length_m })
    }
}

/// Survey settings that passed [`SurveySettings::check`] for a route of a given length: what a
/// survey is simulated from (`robot::dataset::PoseRun`), so that it is never checked twice and
/// never used on another route. Read its fields through `Deref`.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedSurvey {
    settings: SurveySettings,
    route_length_m: f64,
}

impl CheckedSurvey {
    /// The length of the route the settings were checked for, m.
    pub fn route_length_m(&self) -> f64 {
        self.route_length_m
    }
}

impl std::ops::Deref for CheckedSurvey {
    type Target = SurveySettings;
    fn deref(&self) -> &SurveySettings {
        &self.settings
    }
}
