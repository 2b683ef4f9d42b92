//! Peak detection on an envelope: local maxima above a threshold that stand out from their
//! surroundings, at least a minimum separation apart (the strongest kept first), refined to
//! sub-sample position by a parabola through the peak and its neighbours.
//!
//! "Stand out" is a prominence test: within `window` samples on each side (about the width of
//! one echo in the envelope) the envelope must fall below `1 − prominence` of the peak's height. Ripple on a plateau (the
//! envelope filter passes some of h²'s double-frequency content) is thus not an echo.

/// A detected peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Position in samples (fractional).
    pub position: f64,
    /// Envelope value at the peak.
    pub height: f64,
}

/// Peaks of `env` in `[start, end)` higher than `threshold`, at least `min_separation` samples
/// apart, with relative `prominence` in [0, 1) within `window` samples.
pub fn find_peaks(env: &[f64], start: usize, end: usize, threshold: f64, min_separation: f64, prominence: f64, window: usize) -> Vec<Peak> {
    let end = end.min(env.len());
    let mut cands: Vec<Peak> = Vec::new();
    for i in start.max(1)..end.saturating_sub(1) {
        let v = env[i];
        let w = window.max(1);
        let stands_out = |range: std::ops::Range<usize>| env[range].iter().any(|&u| u < (1.0 - prominence) * v);
        if v > threshold
            && v >= env[i - 1]
            && v > env[i + 1]
            && stands_out(i.saturating_sub(w)..i)
            && stands_out(i + 1..(i + 1 + w).min(env.len()))
        {
            let (a, b, c) = (env[i - 1], v, env[i + 1]);
            let denom = a - 2.0 * b + c;
            let offset = if denom.abs() > 1e-300 { (0.5 * (a - c) / denom).clamp(-0.5, 0.5) } else { 0.0 };
            cands.push(Peak { position: i as f64 + offset, height: b - 0.25 * (a - c) * offset });
        }
    }
    cands.sort_by(|p, q| q.height.total_cmp(&p.height));
    let mut kept: Vec<Peak> = Vec::new();
    for p in cands {
        if kept.iter().all(|k| (k.position - p.position).abs() >= min_separation) {
            kept.push(p);
        }
    }
    kept.sort_by(|p, q| p.position.total_cmp(&q.position));
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_separated_peaks_with_subsample_position() {
        let env: Vec<f64> = (0..200)
            .map(|i| {
                let x = i as f64;
                (-(x - 50.3f64).powi(2) / 20.0).exp()
                    + 0.5 * (-(x - 120.0f64).powi(2) / 20.0).exp()
                    + 0.3 * (-(x - 124.0f64).powi(2) / 20.0).exp()
            })
            .collect();
        let p = find_peaks(&env, 0, 200, 0.1, 10.0, 0.0, 10);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!((p[0].position - 50.3).abs() < 0.05);
        assert!(find_peaks(&env, 0, 200, 2.0, 10.0, 0.0, 10).is_empty());
        // A ripple that does not fall by 20 % within the window is not a peak.
        let flat: Vec<f64> = (0..200).map(|i| 1.0 + 0.05 * (i as f64 * 0.5).sin()).collect();
        assert!(find_peaks(&flat, 0, 200, 0.1, 10.0, 0.2, 10).is_empty());
    }
}
