//! The emitted chirp.

use super::settings::{ChirpSettings, SweepKind};
use std::f64::consts::PI;

/// Samples of the chirp at `sample_rate_hz`: a linear sweep
/// sin(2π(f₀t + (f₁−f₀)t²/(2T))) or an exponential sweep
/// sin(2πf₀T/ln(f₁/f₀)·(e^{t·ln(f₁/f₀)/T} − 1)) (Farina 2000), with raised-cosine fades.
pub fn chirp(s: &ChirpSettings, sample_rate_hz: u32) -> Vec<f64> {
    let fs = sample_rate_hz as f64;
    let n = (s.duration_s * fs).round() as usize;
    let t_end = s.duration_s;
    let fade_n = (s.fade_s * fs).round() as usize;
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            let phase = match s.kind {
                SweepKind::Linear => 2.0 * PI * (s.start_hz * t + (s.end_hz - s.start_hz) * t * t / (2.0 * t_end)),
                SweepKind::Exponential => {
                    let r = (s.end_hz / s.start_hz).ln();
                    2.0 * PI * s.start_hz * t_end / r * ((t * r / t_end).exp() - 1.0)
                }
            };
            let fade = if fade_n == 0 {
                1.0
            } else if i < fade_n {
                0.5 - 0.5 * (PI * i as f64 / fade_n as f64).cos()
            } else if i >= n - fade_n {
                0.5 - 0.5 * (PI * (n - 1 - i) as f64 / fade_n as f64).cos()
            } else {
                1.0
            };
            s.amplitude * fade * phase.sin()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The instantaneous frequency (from zero crossings) follows the sweep law.
    #[test]
    fn linear_sweep_frequency_rises_linearly() {
        let s = ChirpSettings { fade_s: 0.0, ..ChirpSettings::default() };
        let x = chirp(&s, 16000);
        assert_eq!(x.len(), 16000);
        let crossings = |a: usize, b: usize| x[a..b].windows(2).filter(|w| w[0] < 0.0 && w[1] >= 0.0).count() as f64;
        // Over the middle 0.1 s the mean frequency is f(0.5 s) = 1050 Hz.
        let f_mid = crossings(7200, 8800) / 0.1;
        assert!((f_mid - 1050.0).abs() < 15.0, "{f_mid}");
    }
}
