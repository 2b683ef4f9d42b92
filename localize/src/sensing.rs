//! The sensing front-end (paper Sections III-B, III-C): recording → echo distances.
//!
//! deconvolution and band-pass → suppression of the direct sound → envelope → peaks above a
//! threshold relative to the strongest peak → ξ = c·κ/2 up to a maximum range.
//!
//! The direct speaker-to-microphone sound is suppressed by blanking echo distances below
//! `blank_m` (default 0.4 m: the band-passed direct pulse lasts about ±2 ms, 0.34 m of ξ).
//! Keeping echoes from 0.4 m on lets a robot that starts next to a manhole hear it.

use crate::dataset::echoes::{Echoes, RecordingEchoes};
use crate::dataset::survey::Survey;
use crate::dsp::deconvolution::Deconvolver;
use crate::dsp::dispersion::Dispersion;
use crate::dsp::envelope::{hilbert_envelope, rms_envelope};
use crate::dsp::peaks::find_peaks;
use crate::error::{LocalizeError, Result};
use crate::files::read_wav;
use rayon::prelude::*;
use std::path::Path;

/// The front end listens this far beyond the route's length by default, m: a robot at one end
/// still hears the far end's manhole, with room for the manhole's own depth.
pub const RANGE_MARGIN_M: f64 = 5.0;

/// Envelope method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvelopeKind {
    /// Square, centred moving average, square root (the paper's).
    Rms,
    /// |analytic signal|.
    Hilbert,
}

/// Front-end settings (defaults: the paper's, Section IV-B).
#[derive(Debug, Clone, PartialEq)]
pub struct FrontEndSettings {
    /// Band-pass edges in Hz (default 400–1200).
    pub band_hz: (f64, f64),
    /// Butterworth order (default 4).
    pub band_order: u32,
    /// Deconvolution regularisation λ, ε = λ·max|S|² (default 1e-3).
    pub lambda: f64,
    /// Envelope method (default RMS).
    pub envelope: EnvelopeKind,
    /// Envelope low-pass length in samples at 16 kHz (default 50; scaled with the sample rate).
    pub envelope_len_16k: usize,
    /// Peak threshold relative to the strongest peak (default 0.02).
    pub threshold: f64,
    /// Minimum separation of peaks in m of ξ (default 0.2, about the c/2B resolution).
    pub min_separation_m: f64,
    /// A peak must fall by this share of its height within one envelope length on each side
    /// (default 0.2).
    pub prominence: f64,
    /// A peak must exceed this many times the median of the envelope, a robust estimate of
    /// the noise floor (default 0: off; 3 keeps noise out at low SNR, where the relative
    /// threshold alone lets it through).
    pub noise_factor: f64,
    /// Echo distances below this are the direct sound and are dropped, in m (default 0.4).
    pub blank_m: f64,
    /// Largest echo distance in m (default: route length + [`RANGE_MARGIN_M`]).
    pub max_range_m: Option<f64>,
}

impl Default for FrontEndSettings {
    fn default() -> Self {
        Self {
            band_hz: (400.0, 1200.0),
            band_order: 4,
            lambda: 1e-3,
            envelope: EnvelopeKind::Rms,
            envelope_len_16k: 50,
            threshold: 0.02,
            min_separation_m: 0.2,
            prominence: 0.2,
            noise_factor: 0.0,
            blank_m: 0.4,
            max_range_m: None,
        }
    }
}

impl FrontEndSettings {
    /// Checks every field (the message names it): the only way to the [`CheckedFrontEnd`] the
    /// front end takes (linfa's `ParamGuard` pattern). The band's upper edge is checked against
    /// the recordings' Nyquist frequency where they are known, by [`FrontEnd::new`].
    pub fn check(self) -> Result<CheckedFrontEnd> {
        let bad = |field: &str, what: String| Err(LocalizeError::Input(format!("front end: {field} {what}")));
        let (lo, hi) = self.band_hz;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return bad("band_hz", format!("must satisfy 0 < low < high, got {lo}–{hi} Hz"));
        }
        if !(1..=16).contains(&self.band_order) {
            return bad("band_order", format!("must lie in 1..=16, got {}", self.band_order));
        }
        if !(self.lambda.is_finite() && self.lambda > 0.0) {
            return bad("lambda", format!("must be a positive number, got {}", self.lambda));
        }
        if !(1..=100_000).contains(&self.envelope_len_16k) {
            return bad("envelope_len_16k", format!("must lie in 1..=100000 samples, got {}", self.envelope_len_16k));
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0 && self.threshold < 1.0) {
            return bad("threshold", format!("must lie in (0, 1), got {}", self.threshold));
        }
        if !(self.prominence.is_finite() && (0.0..=1.0).contains(&self.prominence)) {
            return bad("prominence", format!("must lie in [0, 1], got {}", self.prominence));
        }
        for (field, v) in [("min_separation_m", self.min_separation_m), ("noise_factor", self.noise_factor), ("blank_m", self.blank_m)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("must be a number ≥ 0, got {v}"));
            }
        }
        if let Some(r) = self.max_range_m
            && !(r.is_finite() && r > self.blank_m)
        {
            return bad("max_range_m", format!("must be a number of m beyond blank_m ({}), got {r}", self.blank_m));
        }
        Ok(CheckedFrontEnd(self))
    }
}

/// Front-end settings that passed [`FrontEndSettings::check`]: what the front end takes. Read
/// its fields through `Deref`; to change one, take [`CheckedFrontEnd::into_inner`] and check
/// again.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CheckedFrontEnd(FrontEndSettings);

impl CheckedFrontEnd {
    /// The settings, to change and check again.
    pub fn into_inner(self) -> FrontEndSettings {
        self.0
    }
}

impl std::ops::Deref for CheckedFrontEnd {
    type Target = FrontEndSettings;
    fn deref(&self) -> &FrontEndSettings {
        &self.0
    }
}

/// One processed recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Processed {
    /// The echoes.
    pub echoes: RecordingEchoes,
    /// The envelope (for pictures), up to the maximum range.
    pub envelope: Vec<f64>,
    /// Problems noticed (clipping, silence).
    pub warnings: Vec<String>,
}

/// A planned front-end for one survey.
#[derive(Debug)]
pub struct FrontEnd {
    settings: CheckedFrontEnd,
    deconv: Deconvolver,
    sample_rate_hz: f64,
    c: f64,
    max_range_m: f64,
    recording_len: usize,
    /// The pipe's dispersion, removed from every range when the bore is known.
    dispersion: Option<Dispersion>,
}

impl FrontEnd {
    /// Plans for `chirp`, recordings of `recording_len` samples, `sample_rate_hz`, speed `c`.
    pub fn new(
        settings: CheckedFrontEnd,
        chirp: &[f64],
        recording_len: usize,
        sample_rate_hz: f64,
        c: f64,
        route_length_m: f64,
    ) -> Result<Self> {
        let nyq = sample_rate_hz / 2.0;
        let (lo, hi) = settings.band_hz;
        if !(lo > 0.0 && hi > lo && hi < nyq) {
            return Err(LocalizeError::Input(format!("band-pass {lo}–{hi} Hz must satisfy 0 < low < high < Nyquist ({nyq} Hz)")));
        }
        if chirp.len() > recording_len {
            return Err(LocalizeError::Input(format!(
                "the chirp ({} samples) is longer than the recordings ({recording_len} samples)",
                chirp.len()
            )));
        }
        let max_range_m = settings.max_range_m.unwrap_or(route_length_m + RANGE_MARGIN_M);
        let deconv = Deconvolver::new(chirp, recording_len, sample_rate_hz, settings.lambda, settings.band_hz, settings.band_order);
        Ok(Self { settings, deconv, sample_rate_hz, c, max_range_m, recording_len, dispersion: None })
    }

    /// The same front end ranging echoes in a pipe of internal diameter `diameter_m`: each
    /// range is corrected for the wall's viscothermal dispersion over the band it keeps
    /// ([`Dispersion`]); with `None`, ranges are at c.
    pub fn with_pipe(self, diameter_m: Option<f64>) -> Self {
        let dispersion = diameter_m.map(|d| Dispersion::new(d, self.settings.band_hz, self.c));
        Self { dispersion, ..self }
    }

    fn samples_of(&self, xi_m: f64) -> usize {
        (2.0 * xi_m / self.c * self.sample_rate_hz).ceil() as usize
    }

    /// Processes one recording named `file`.
    pub fn process(&self, file: &str, recording: &[f64]) -> Processed {
        let mut warnings = Vec::new();
        let clipped = recording.iter().filter(|v| v.abs() >= 0.999).count();
        if clipped > recording.len() / 1000 {
            warnings.push(format!("{file}: {clipped} samples at full scale — the recording is clipped; echoes may be distorted"));
        }
        if recording.len() < self.recording_len {
            warnings.push(format!("{file}: shorter than the other recordings; zero-padded"));
        }
        let n_out = self.samples_of(self.max_range_m) + 2;
        let h = self.deconv.impulse_response(recording, n_out);
        let env_len = ((self.settings.envelope_len_16k as f64) * self.sample_rate_hz / 16000.0).round() as usize;
        let env = match self.settings.envelope {
            EnvelopeKind::Rms => rms_envelope(&h, env_len),
            EnvelopeKind::Hilbert => hilbert_envelope(&h),
        };
        let start = self.samples_of(self.settings.blank_m);
        let strongest = env.iter().skip(start).fold(0.0_f64, |m, &v| m.max(v));
        let mut echoes = RecordingEchoes { file: file.to_string(), distances_m: Vec::new(), amplitudes: Vec::new() };
        if strongest <= 1e-12 {
            warnings.push(format!("{file}: silent after deconvolution — no echoes"));
            return Processed { echoes, envelope: env, warnings };
        }
        let sep = 2.0 * self.settings.min_separation_m / self.c * self.sample_rate_hz;
        let mut rest: Vec<f64> = env[start.min(env.len())..].to_vec();
        let median = if rest.is_empty() {
            0.0
        } else {
            let mid = rest.len() / 2;
            *rest.select_nth_unstable_by(mid, f64::total_cmp).1
        };
        let threshold = (self.settings.threshold * strongest).max(self.settings.noise_factor * median);
        for p in find_peaks(&env, start, env.len(), threshold, sep, self.settings.prominence, env_len) {
            let at_c = self.c * p.position / self.sample_rate_hz / 2.0;
            let xi = self.dispersion.as_ref().map_or(at_c, |d| d.range(at_c));
            if xi <= self.max_range_m {
                echoes.distances_m.push(xi);
                echoes.amplitudes.push(p.height);
            }
        }
        let top = echoes.amplitudes.iter().fold(0.0_f64, |m, &a| m.max(a));
        for a in &mut echoes.amplitudes {
            *a /= top;
        }
        Processed { echoes, envelope: env, warnings }
    }
}

/// A survey folder read into memory.
#[derive(Debug, Clone)]
pub struct LoadedSurvey {
    /// The manifest.
    pub survey: Survey,
    /// The chirp samples.
    pub chirp: Vec<f64>,
    /// (file name, samples) per recording.
    pub recordings: Vec<(String, Vec<f64>)>,
}

/// Reads survey.toml, the chirp and every recording, checking sample rates.
pub fn load_survey(dir: &Path) -> Result<LoadedSurvey> {
    let manifest = dir.join("survey.toml");
    let survey = Survey::from_file(&manifest)?;
    if survey.measurement_level {
        return Err(LocalizeError::invalid(
            &manifest,
            "measurement_level = true: this dataset was simulated without acoustics and has no recordings to detect echoes in; its echoes are in echoes.json (`echopipe localize` uses them)",
        ));
    }
    let read = |name: &str| -> Result<Vec<f64>> {
        let path = dir.join(name);
        let w = read_wav(&path)?;
        if w.sample_rate_hz != survey.sample_rate_hz {
            return Err(LocalizeError::invalid(
                &path,
                format!("sample rate is {} Hz, but survey.toml declares sample_rate_hz = {}", w.sample_rate_hz, survey.sample_rate_hz),
            ));
        }
        Ok(w.samples)
    };
    let chirp = read(&survey.chirp_file)?;
    let recordings = survey.recordings.par_iter().map(|r| Ok((r.file.clone(), read(&r.file)?))).collect::<Result<Vec<_>>>()?;
    Ok(LoadedSurvey { survey, chirp, recordings })
}

/// Runs the front-end over a loaded survey, in parallel (results in survey order).
pub fn detect(loaded: &LoadedSurvey, settings: CheckedFrontEnd) -> Result<(Echoes, Vec<Processed>)> {
    let s = &loaded.survey;
    let len = loaded.recordings.iter().map(|r| r.1.len()).max().unwrap_or(0);
    if loaded.chirp.len() > len {
        return Err(LocalizeError::invalid(
            &s.chirp_file,
            format!("the chirp ({} samples) is longer than the recordings ({len} samples)", loaded.chirp.len()),
        ));
    }
    let fe = FrontEnd::new(settings, &loaded.chirp, len, s.sample_rate_hz as f64, s.speed_of_sound_mps, s.route_length_m)?
        .with_pipe(s.pipe_diameter_m);
    let processed: Vec<Processed> = loaded.recordings.par_iter().map(|(f, x)| fe.process(f, x)).collect();
    let echoes = Echoes { speed_of_sound_mps: s.speed_of_sound_mps, recordings: processed.iter().map(|p| p.echoes.clone()).collect() };
    Ok((echoes, processed))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chirp(fs: f64) -> Vec<f64> {
        (0..16000)
            .map(|i| {
                let t = i as f64 / fs;
                0.5 * (2.0 * std::f64::consts::PI * (100.0 * t + 1900.0 * t * t / 2.0)).sin()
            })
            .collect()
    }

    fn convolve(x: &[f64], taps: &[(usize, f64)], n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        for &(d, a) in taps {
            for (i, v) in x.iter().enumerate() {
                if i + d < n {
                    out[i + d] += a * v;
                }
            }
        }
        out
    }

    #[test]
    fn known_impulses_come_back_within_a_millimetre() {
        let fs = 16000.0;
        let c = 343.0;
        let x = chirp(fs);
        // Direct sound, and echoes at 3.2, 7.9 and 15.4 m (whole-sample delays).
        let taps = [(0, 1.0), (299, -0.5), (737, 0.3), (1437, 0.2)];
        let rec = convolve(&x, &taps, 24000);
        let fe = FrontEnd::new(CheckedFrontEnd::default(), &x, rec.len(), fs, c, 20.0).unwrap();
        let p = fe.process("synthetic", &rec);
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        let truth: Vec<f64> = taps[1..].iter().map(|&(d, _)| c * d as f64 / fs / 2.0).collect();
        assert_eq!(p.echoes.distances_m.len(), truth.len(), "{:?}", p.echoes.distances_m);
        for (d, t) in p.echoes.distances_m.iter().zip(&truth) {
            assert!((d - t).abs() < 1e-3, "{d} vs {t}");
        }
        // Amplitudes are relative to the strongest echo.
        assert!((p.echoes.amplitudes[0] - 1.0).abs() < 1e-9);
        assert!((p.echoes.amplitudes[1] - 0.6).abs() < 0.1, "{:?}", p.echoes.amplitudes);
    }

    #[test]
    fn silence_gives_no_echoes_and_a_warning_clipping_a_warning() {
        let x = chirp(16000.0);
        let fe = FrontEnd::new(CheckedFrontEnd::default(), &x, 24000, 16000.0, 343.0, 20.0).unwrap();
        let p = fe.process("quiet.wav", &vec![0.0; 24000]);
        assert!(p.echoes.distances_m.is_empty());
        assert!(p.warnings.iter().any(|w| w.contains("quiet.wav") && w.contains("silent")), "{:?}", p.warnings);
        let loud: Vec<f64> = convolve(&x, &[(0, 1.0), (500, 0.5)], 24000).iter().map(|v| (v * 10.0).clamp(-1.0, 1.0)).collect();
        let p = fe.process("loud.wav", &loud);
        assert!(p.warnings.iter().any(|w| w.contains("loud.wav") && w.contains("clipped")), "{:?}", p.warnings);
    }

    #[test]
    fn every_bad_front_end_setting_is_refused_by_name() {
        assert!(FrontEndSettings::default().check().is_ok());
        let d = FrontEndSettings::default;
        for (s, field) in [
            (FrontEndSettings { band_hz: (1200.0, 400.0), ..d() }, "band_hz"),
            (FrontEndSettings { band_order: 0, ..d() }, "band_order"),
            (FrontEndSettings { lambda: -1.0, ..d() }, "lambda"),
            (FrontEndSettings { envelope_len_16k: 0, ..d() }, "envelope_len_16k"),
            (FrontEndSettings { threshold: 1.5, ..d() }, "threshold"),
            (FrontEndSettings { prominence: f64::NAN, ..d() }, "prominence"),
            (FrontEndSettings { min_separation_m: -0.1, ..d() }, "min_separation_m"),
            (FrontEndSettings { noise_factor: f64::INFINITY, ..d() }, "noise_factor"),
            (FrontEndSettings { blank_m: -1.0, ..d() }, "blank_m"),
            (FrontEndSettings { max_range_m: Some(0.1), ..d() }, "max_range_m"),
        ] {
            let e = s.check().unwrap_err().to_string();
            assert!(e.contains(&format!("front end: {field} ")), "{field}: {e}");
        }
    }

    #[test]
    fn a_chirp_longer_than_the_recording_is_an_error() {
        let x = chirp(16000.0);
        let e = FrontEnd::new(CheckedFrontEnd::default(), &x, 8000, 16000.0, 343.0, 20.0).unwrap_err().to_string();
        assert!(e.contains("longer than the recordings"), "{e}");
    }
}
