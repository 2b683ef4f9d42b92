//! Banded symmetric positive-definite systems: Cholesky factorisation in O(n·b²).
//!
//! The normal equations of a 1-D pose graph whose edges join poses at most b apart are banded
//! with half-bandwidth b, so their cost grows with the number of edges, not with poses squared.

/// A symmetric matrix stored by its lower band: `rows[i][k]` is A[i][i − k], k = 0..=b.
#[derive(Debug, Clone, PartialEq)]
pub struct BandedMatrix {
    n: usize,
    b: usize,
    rows: Vec<Vec<f64>>,
}

impl BandedMatrix {
    /// An n×n zero matrix of half-bandwidth b.
    pub fn zeros(n: usize, b: usize) -> Self {
        Self { n, b, rows: vec![vec![0.0; b + 1]; n] }
    }

    /// Size.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Adds v to A(i, j) (and, by symmetry, A(j, i)); |i − j| must not exceed the bandwidth.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (hi, lo) = if i >= j { (i, j) } else { (j, i) };
        debug_assert!(hi - lo <= self.b);
        self.rows[hi][hi - lo] += v;
    }

    /// A(i, j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (hi, lo) = if i >= j { (i, j) } else { (j, i) };
        if hi - lo > self.b { 0.0 } else { self.rows[hi][hi - lo] }
    }

    /// Cholesky factor L (A = L·Lᵀ), in the same banded layout; None if A is not positive
    /// definite.
    pub fn cholesky(&self) -> Option<BandedMatrix> {
        let (n, b) = (self.n, self.b);
        let mut l = BandedMatrix::zeros(n, b);
        for i in 0..n {
            let j0 = i.saturating_sub(b);
            for j in j0..=i {
                let mut s = self.get(i, j);
                let k0 = j0.max(j.saturating_sub(b));
                for k in k0..j {
                    s -= l.get(i, k) * l.get(j, k);
                }
                if i == j {
                    if s <= 0.0 || !s.is_finite() {
                        return None;
                    }
                    l.rows[i][0] = s.sqrt();
                } else {
                    l.rows[i][i - j] = s / l.rows[j][0];
                }
            }
        }
        Some(l)
    }

    /// Solves L·Lᵀ·x = rhs with `self` a Cholesky factor.
    pub fn cholesky_solve(&self, rhs: &[f64]) -> Vec<f64> {
        let (n, b) = (self.n, self.b);
        let mut y = rhs.to_vec();
        for i in 0..n {
            for k in i.saturating_sub(b)..i {
                y[i] -= self.get(i, k) * y[k];
            }
            y[i] /= self.rows[i][0];
        }
        for i in (0..n).rev() {
            for k in i + 1..(i + b + 1).min(n) {
                y[i] -= self.get(k, i) * y[k];
            }
            y[i] /= self.rows[i][0];
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against a dense solve by Gaussian elimination on a random banded SPD matrix.
    #[test]
    fn banded_cholesky_solves_like_dense_elimination() {
        let (n, b) = (40, 3);
        let mut a = BandedMatrix::zeros(n, b);
        let mut dense = vec![vec![0.0; n]; n];
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5
        };
        for i in 0..n {
            for j in i.saturating_sub(b)..i {
                let v = rnd();
                a.add(i, j, v);
                dense[i][j] += v;
                dense[j][i] += v;
            }
            a.add(i, i, 4.0);
            dense[i][i] += 4.0;
        }
        let rhs: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let x = a.cholesky().unwrap().cholesky_solve(&rhs);
        // Dense elimination.
        let mut m = dense.clone();
        let mut r = rhs.clone();
        for c in 0..n {
            for row in c + 1..n {
                let f = m[row][c] / m[c][c];
                for k in c..n {
                    m[row][k] -= f * m[c][k];
                }
                r[row] -= f * r[c];
            }
        }
        let mut y = vec![0.0; n];
        for i in (0..n).rev() {
            y[i] = (r[i] - (i + 1..n).map(|k| m[i][k] * y[k]).sum::<f64>()) / m[i][i];
        }
        for (p, q) in x.iter().zip(&y) {
            assert!((p - q).abs() < 1e-10);
        }
        let mut bad = BandedMatrix::zeros(2, 1);
        bad.add(0, 0, -1.0);
        assert!(bad.cholesky().is_none());
    }
}
