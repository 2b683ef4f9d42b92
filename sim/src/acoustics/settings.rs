//! The synthesizer's settings: the `[synthesis]` table of a layout, checked once.

use crate::error::{ConfigError, Result, SimError};

/// Synthesizer settings from the `[synthesis]` table, with defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthesisSettings {
    /// Most reflections on one path (default 4).
    pub max_order: u32,
    /// Relative amplitude below which a path is dropped (default 1e-3, −60 dB).
    pub amplitude_floor: f64,
    /// Sample rate in Hz (default 16000).
    pub sample_rate_hz: u32,
    /// Impulse-response length in s (default 0.5).
    pub duration_s: f64,
    /// Frequency in Hz at which arrival amplitudes are labelled (default 800).
    pub reference_frequency_hz: f64,
    /// How impulse responses are computed (default paths).
    pub method: SynthesisMethod,
    /// Radial position of the robot's loudspeaker and microphone as a share of its pipe's
    /// radius, 0 on the axis to 1 at the wall (default 0). Off the axis the sensor excites the
    /// (1,1) mode above its cut-on (see [`super::sensor_mode`]).
    pub sensor_radius_ratio: f64,
    /// How plain three-way junctions scatter (default PlaneWave: `plane_wave` in a layout).
    pub junction: JunctionModel,
}

/// The model of a plain junction of three pipes (a T or Y lateral connection).
///
/// * `plane_wave`: pressure continuity and conservation of volume flow, frequency independent
///   (an equal T reflects −1/3), the paper's model.
/// * `t_joint`: the same plus the junction's acoustic masses (Dubos et al. 1999), a shunt
///   inertance on the side branch and a series one along the main, which turn the reflection's
///   phase with frequency (−152° at 1 kHz for an equal 150 mm T) and move the lateral's
///   resonances. Derived for a 90° T; applied to a Y as an approximation. Junctions of other
///   degrees and manholes keep the plane-wave model (docs/physics.md §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JunctionModel {
    /// Plane-wave junction (default).
    #[default]
    PlaneWave,
    /// Plane-wave junction with the T-joint's masses.
    TJoint,
}

/// How impulse responses are computed.
///
/// * `paths`: the path synthesizer. Every arrival is a windowed FIR at its exact delay; the
///   search stops at `max_order` reflections and below `amplitude_floor`. Its cost grows with
///   the number of paths (exponentially with the order in a network with loops or many
///   features) and not with the response length.
/// * `exact`: the frequency-domain network solver, the exact plane-wave answer with every
///   order of reflection. Its cost grows with the number of frequency bins times the
///   network's size, and not with the order. Arrival labels (truth.json) still come from the
///   path search, which is the only place they can come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SynthesisMethod {
    /// Enumerated paths (default).
    #[default]
    Paths,
    /// The exact frequency-domain solver.
    Exact,
}

impl Default for SynthesisSettings {
    fn default() -> Self {
        Self {
            max_order: 4,
            amplitude_floor: 1e-3,
            sample_rate_hz: 16_000,
            duration_s: 0.5,
            reference_frequency_hz: 800.0,
            method: SynthesisMethod::Paths,
            sensor_radius_ratio: 0.0,
            junction: JunctionModel::PlaneWave,
        }
    }
}

/// The `[synthesis]` table.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SynthesisSpec {
    /// Most reflections on one path (default 4).
    max_order: Option<u32>,
    /// Paths whose amplitude falls below this share of the direct sound are dropped (default 1e-3).
    amplitude_floor: Option<f64>,
    /// Sample rate of rendered impulse responses in Hz (default 16000).
    sample_rate_hz: Option<u32>,
    /// Impulse-response length in s (default 0.5).
    duration_s: Option<f64>,
    /// Frequency at which arrival amplitudes are labelled, in Hz (default 800, mid-band).
    reference_frequency_hz: Option<f64>,
    /// `paths` (default) or `exact` (see `SynthesisMethod`).
    method: Option<SynthesisMethod>,
    /// Radial sensor position r/a, 0 (axis, default) to 1 (wall).
    sensor_radius_ratio: Option<f64>,
    /// `plane_wave` (default) or `t_joint` (see `JunctionModel`).
    junction: Option<JunctionModel>,
}

impl SynthesisSettings {
    /// Reads a layout's `[synthesis]` table (`None` when it has none), filling in the
    /// defaults and checking every field; `source` names the file in errors.
    pub fn from_table(table: Option<&toml::Table>, source: &str) -> Result<CheckedSynthesis> {
        let s: SynthesisSpec = crate::network::layout::read_table(table, source, "synthesis")?;
        let d = SynthesisSettings::default();
        let out = SynthesisSettings {
            max_order: s.max_order.unwrap_or(d.max_order),
            amplitude_floor: s.amplitude_floor.unwrap_or(d.amplitude_floor),
            sample_rate_hz: s.sample_rate_hz.unwrap_or(d.sample_rate_hz),
            duration_s: s.duration_s.unwrap_or(d.duration_s),
            reference_frequency_hz: s.reference_frequency_hz.unwrap_or(d.reference_frequency_hz),
            method: s.method.unwrap_or(d.method),
            sensor_radius_ratio: s.sensor_radius_ratio.unwrap_or(d.sensor_radius_ratio),
            junction: s.junction.unwrap_or(d.junction),
        };
        out.check(source)
    }

    /// Checks every field (the errors name `source` and the `[synthesis]` field): the only way
    /// to the [`CheckedSynthesis`] the synthesizer takes.
    pub fn check(self, source: &str) -> Result<CheckedSynthesis> {
        let out = self;
        let e = |f: &str, m: String| -> SimError { ConfigError::new(source, "synthesis", f, m).into() };
        if out.max_order == 0 {
            return Err(e("max_order", "must be at least 1".into()));
        }
        if !(out.amplitude_floor.is_finite() && out.amplitude_floor > 0.0 && out.amplitude_floor < 1.0) {
            return Err(e("amplitude_floor", format!("must lie in (0, 1), got {}", out.amplitude_floor)));
        }
        if !(1000..=384_000).contains(&out.sample_rate_hz) {
            return Err(e("sample_rate_hz", format!("must lie in 1000..=384000 Hz, got {}", out.sample_rate_hz)));
        }
        if !(out.duration_s.is_finite() && out.duration_s > 0.0 && out.duration_s <= 60.0) {
            return Err(e("duration_s", format!("must lie in (0, 60] s, got {}", out.duration_s)));
        }
        let nyquist = out.sample_rate_hz as f64 / 2.0;
        if !(out.reference_frequency_hz > 0.0 && out.reference_frequency_hz < nyquist) {
            return Err(e("reference_frequency_hz", format!("must lie in (0, {nyquist}) Hz, got {}", out.reference_frequency_hz)));
        }
        if !(0.0..=1.0).contains(&out.sensor_radius_ratio) {
            return Err(e(
                "sensor_radius_ratio",
                format!("must lie in [0, 1] (0 on the axis, 1 at the wall), got {}", out.sensor_radius_ratio),
            ));
        }
        Ok(CheckedSynthesis(out))
    }
}

/// Synthesis settings that passed [`SynthesisSettings::check`]: what the synthesizer takes, so
/// that it never checks them again (linfa's `ParamGuard` pattern). Read its fields through
/// `Deref`; to change one, take [`CheckedSynthesis::into_inner`] and check again.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CheckedSynthesis(SynthesisSettings);

impl CheckedSynthesis {
    /// The settings, to change and check again.
    pub fn into_inner(self) -> SynthesisSettings {
        self.0
    }

    /// The same settings rendering at a survey's sample rate and for its listening time. The
    /// survey's own check bounds both (`robot::settings::SurveySettings::check`), so the errors
    /// name the survey's fields, not these.
    pub(crate) fn for_survey(self, sample_rate_hz: u32, duration_s: f64) -> Self {
        CheckedSynthesis(SynthesisSettings { sample_rate_hz, duration_s, ..self.0 })
    }
}

impl std::ops::Deref for CheckedSynthesis {
    type Target = SynthesisSettings;
    fn deref(&self) -> &SynthesisSettings {
        &self.0
    }
}
