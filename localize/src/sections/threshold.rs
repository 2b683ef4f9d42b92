//! The divergence threshold of Algorithm 2: 2-means clustering of the divergence values, then
//! ε_d = mean + standard deviation of the lower cluster.

/// Result of the 2-means split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    /// ε_d.
    pub epsilon: f64,
    /// Standard deviation of the lower cluster (used as the sigmoid's scale).
    pub scale: f64,
}

/// 1-D k-means with k = 2 (Lloyd's iterations from the minimum and maximum).
pub fn two_means(values: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let (mut c1, mut c2) = (lo, hi);
    let mut split = (Vec::new(), Vec::new());
    for _ in 0..100 {
        let (a, b): (Vec<f64>, Vec<f64>) = values.iter().partition(|&&v| (v - c1).abs() <= (v - c2).abs());
        let mean = |v: &[f64], fallback: f64| {
            if v.is_empty() { fallback } else { v.iter().sum::<f64>() / v.len() as f64 }
        };
        let (n1, n2) = (mean(&a, c1), mean(&b, c2));
        split = (a, b);
        if n1 == c1 && n2 == c2 {
            break;
        }
        c1 = n1;
        c2 = n2;
    }
    Some(split)
}

/// ε_d = mean + std of the lower cluster. The scale is that std, floored at 5 % of ε_d so a
/// perfectly tight cluster still gives a smooth sigmoid.
pub fn threshold(values: &[f64]) -> Option<Threshold> {
    let (lower, _) = two_means(values)?;
    if lower.is_empty() {
        return None;
    }
    let n = lower.len() as f64;
    let mean = lower.iter().sum::<f64>() / n;
    let std = (lower.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let epsilon = mean + std;
    Some(Threshold { epsilon, scale: std.max(0.05 * epsilon).max(1e-9) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_groups_are_separated() {
        let v = [0.1, 0.2, 0.15, 0.12, 5.0, 5.5, 6.0];
        let (a, b) = two_means(&v).unwrap();
        assert_eq!(a.len(), 4);
        assert_eq!(b.len(), 3);
        let t = threshold(&v).unwrap();
        let mean = (0.1 + 0.2 + 0.15 + 0.12) / 4.0;
        assert!(t.epsilon > mean && t.epsilon < 0.3);
    }
}
