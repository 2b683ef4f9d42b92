//! Numerical kernels shared by the signal processing and the pose graph.

/// Σ aᵢbᵢ of two equal-length slices, in four interleaved partial sums (which the compiler
/// turns into SIMD lanes; a single running sum cannot be reordered and runs at one
/// multiply-add per cycle). The rounding differs from a sequential sum by a few ulps, the
/// same on every run and thread count. The RMS envelope's weighted sum and the envelope
/// Cholesky's inner products spend most of their time here.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    let mut acc = [0.0; 4];
    for (x, y) in ca.zip(cb) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}
