//! Symmetric Kullback–Leibler divergence between pose densities (Algorithm 2):
//! D^Λ = ½(D(p₁‖p₂) + D(p₂‖p₁)), D(p‖q) = Σ p·log(p/q).
//!
//! Only pairs at most `band` poses apart are computed; beyond, the odometry term of the
//! same-section probability is negligible anyway (see `partition`), and this keeps the cost
//! linear in the number of poses.

/// D(p‖q).
pub fn kl(p: &[f64], q: &[f64]) -> f64 {
    p.iter().zip(q).map(|(&a, &b)| a * (a / b).ln()).sum()
}

/// Symmetric divergences of pose pairs (t, t + k), k = 1..=band: `out[t][k − 1]`. Uses
/// ½(D(p‖q) + D(q‖p)) = ½Σ(p − q)(ln p − ln q), with each density's logarithm taken once.
pub fn banded_divergences(densities: &[Vec<f64>], band: usize) -> Vec<Vec<f64>> {
    use rayon::prelude::*;
    let n = densities.len();
    let logs: Vec<Vec<f64>> = densities.par_iter().map(|p| p.iter().map(|v| v.ln()).collect()).collect();
    let symmetric = |a: usize, b: usize| -> f64 {
        0.5 * densities[a]
            .iter()
            .zip(&densities[b])
            .zip(logs[a].iter().zip(&logs[b]))
            .map(|((p, q), (lp, lq))| (p - q) * (lp - lq))
            .sum::<f64>()
    };
    (0..n).into_par_iter().map(|t| (1..=band).take_while(|k| t + k < n).map(|k| symmetric(t, t + k)).collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn divergence_is_zero_for_equal_and_positive_otherwise() {
        let p = [0.5, 0.25, 0.25];
        let q = [0.25, 0.5, 0.25];
        assert!(kl(&p, &p).abs() < 1e-15);
        assert!(kl(&p, &q) > 0.0);
        // D(p‖q) by hand: 0.5 ln 2 + 0.25 ln 0.5.
        assert!((kl(&p, &q) - (0.5 * 2f64.ln() + 0.25 * 0.5f64.ln())).abs() < 1e-15);
    }

    #[test]
    fn banded_divergences_equal_the_symmetrised_kl() {
        let d = vec![vec![0.5, 0.25, 0.25], vec![0.25, 0.5, 0.25], vec![0.1, 0.1, 0.8]];
        let b = banded_divergences(&d, 2);
        for (t, row) in b.iter().enumerate() {
            for (k, &v) in row.iter().enumerate() {
                let u = t + k + 1;
                assert!((v - 0.5 * (kl(&d[t], &d[u]) + kl(&d[u], &d[t]))).abs() < 1e-14);
            }
        }
        assert_eq!(b[1].len(), 1);
    }
}
