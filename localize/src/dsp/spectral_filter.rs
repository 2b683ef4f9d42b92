//! A fixed linear filter applied by real FFT: the shared engine of the simulator's
//! convolution with the chirp and the front-end's deconvolution.
//!
//! The filter's spectrum and both FFT plans are made once (the planner pattern of rustfft);
//! `apply` then costs one forward and one inverse FFT and allocates only its output: its
//! FFT-sized work buffers are kept per thread and reused (a fresh 256 KB buffer per call is
//! an mmap, page faults and an munmap, a fifth of a survey's time in system calls). The caller
//! picks an FFT length of at least input + kernel length, so the filtering is linear, not
//! circular.

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::num_complex::Complex64;
use std::cell::RefCell;
use std::sync::Arc;

/// One thread's work buffers: the signal, its spectrum and the FFTs' scratch.
#[derive(Default)]
struct Work {
    signal: Vec<f64>,
    spectrum: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

thread_local! {
    static WORK: RefCell<Work> = RefCell::new(Work::default());
}

/// A planned spectral filter.
pub struct SpectralFilter {
    n_fft: usize,
    max_input_len: usize,
    spectrum: Vec<Complex64>,
    fwd: Arc<dyn RealToComplex<f64>>,
    inv: Arc<dyn ComplexToReal<f64>>,
}

impl std::fmt::Debug for SpectralFilter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpectralFilter").field("n_fft", &self.n_fft).finish()
    }
}

impl SpectralFilter {
    /// Plans an `n_fft`-point filter for inputs of up to `max_input_len` samples. `design`
    /// receives the spectrum of `kernel` (zero-padded to `n_fft`; bin k is at k/n_fft cycles
    /// per sample) and returns the filter's spectrum.
    pub fn new(n_fft: usize, max_input_len: usize, kernel: &[f64], design: impl FnOnce(&[Complex64]) -> Vec<Complex64>) -> Self {
        let mut planner = RealFftPlanner::<f64>::new();
        let fwd = planner.plan_fft_forward(n_fft);
        let inv = planner.plan_fft_inverse(n_fft);
        let mut buf = vec![0.0; n_fft];
        let k = kernel.len().min(n_fft);
        buf[..k].copy_from_slice(&kernel[..k]);
        let mut kernel_spectrum = fwd.make_output_vec();
        fwd.process(&mut buf, &mut kernel_spectrum).expect("buffer sizes come from the plan");
        let scale = 1.0 / n_fft as f64;
        let spectrum = design(&kernel_spectrum).into_iter().map(|v| v * scale).collect();
        Self { n_fft, max_input_len: max_input_len.min(n_fft), spectrum, fwd, inv }
    }

    /// FFT length.
    pub fn n_fft(&self) -> usize {
        self.n_fft
    }

    /// The first `out_len` samples of the filtered input (zero beyond the FFT length).
    pub fn apply(&self, input: &[f64], out_len: usize) -> Vec<f64> {
        WORK.with_borrow_mut(|w| {
            let bins = self.spectrum.len();
            let scratch = self.fwd.get_scratch_len().max(self.inv.get_scratch_len());
            w.signal.clear();
            w.signal.resize(self.n_fft, 0.0);
            w.spectrum.resize(bins, Complex64::new(0.0, 0.0));
            w.scratch.resize(scratch, Complex64::new(0.0, 0.0));
            let n = input.len().min(self.max_input_len);
            w.signal[..n].copy_from_slice(&input[..n]);
            self.fwd.process_with_scratch(&mut w.signal, &mut w.spectrum, &mut w.scratch).expect("buffer sizes come from the plan");
            for (a, g) in w.spectrum.iter_mut().zip(&self.spectrum) {
                *a *= g;
            }
            // Spectra of real signals have real DC and Nyquist bins; clear rounding residue,
            // which the inverse real FFT would reject.
            w.spectrum[0].im = 0.0;
            if let Some(last) = w.spectrum.last_mut() {
                last.im = 0.0;
            }
            self.inv.process_with_scratch(&mut w.spectrum, &mut w.signal, &mut w.scratch).expect("buffer sizes come from the plan");
            let mut out = w.signal[..out_len.min(self.n_fft)].to_vec();
            out.resize(out_len, 0.0);
            out
        })
    }
}
