//! Regularised deconvolution of a recording by the emitted chirp (paper eq. 5), fused with the
//! band-pass into one frequency-domain filter.
//!
//! H = R·S*/(|S|² + ε) (Kirkeby/Nelson regularisation; Farina), with ε = λ·max|S|², λ = 1e-3
//! by default: where the chirp has energy this is R/S, where it has none it tends to 0 instead
//! of amplifying noise. The FFT length is at least len(r) + len(s), so the deconvolution is
//! linear, not circular, and is chosen as a product of 2, 3 and 5 (fast for rustfft). The
//! filter G = S*/(|S|² + ε)·|B|² (band-pass) is computed once per survey; each recording then
//! costs one forward and one inverse real FFT.

use super::bandpass::butterworth_bandpass_power;
use super::spectral_filter::SpectralFilter;

/// The smallest 2^a·3^b·5^c ≥ n.
pub fn fast_len(n: usize) -> usize {
    let mut best = n.next_power_of_two();
    let mut p5 = 1;
    while p5 < best {
        let mut p35 = p5;
        while p35 < best {
            let mut m = p35;
            while m < n {
                m *= 2;
            }
            best = best.min(m);
            p35 *= 3;
        }
        p5 *= 5;
    }
    best
}

/// A planned deconvolution + band-pass for recordings of one length.
#[derive(Debug)]
pub struct Deconvolver {
    filter: SpectralFilter,
}

impl Deconvolver {
    /// Plans for `chirp`, recordings of `recording_len` samples at `sample_rate_hz`, regularisation
    /// `lambda` and a band-pass `band_hz` of order `order`.
    pub fn new(chirp: &[f64], recording_len: usize, sample_rate_hz: f64, lambda: f64, band_hz: (f64, f64), order: u32) -> Self {
        let n_fft = fast_len(recording_len + chirp.len());
        let filter = SpectralFilter::new(n_fft, recording_len, chirp, |s| {
            let max_power = s.iter().map(|c| c.norm_sqr()).fold(0.0, f64::max);
            let eps = (lambda * max_power).max(f64::MIN_POSITIVE);
            s.iter()
                .enumerate()
                .map(|(k, sk)| {
                    let f = k as f64 * sample_rate_hz / n_fft as f64;
                    sk.conj() / (sk.norm_sqr() + eps) * butterworth_bandpass_power(f, band_hz.0, band_hz.1, order)
                })
                .collect()
        });
        Self { filter }
    }

    /// The band-passed impulse response (first `out_len` samples, lags 0, 1, …; the output is
    /// not longer than the FFT).
    pub fn impulse_response(&self, recording: &[f64], out_len: usize) -> Vec<f64> {
        self.filter.apply(recording, out_len.min(self.filter.n_fft()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_lengths_are_smooth_and_minimal() {
        assert_eq!(fast_len(40000), 40000);
        assert_eq!(fast_len(40001), 40500);
        assert_eq!(fast_len(1), 1);
        for n in [7, 97, 1000, 24001] {
            let m = fast_len(n);
            assert!(m >= n);
            let mut r = m;
            for p in [2, 3, 5] {
                while r % p == 0 {
                    r /= p;
                }
            }
            assert_eq!(r, 1);
        }
    }
}
