//! Symmetric positive-definite systems stored by their envelope (skyline): row i keeps the
//! entries from its first non-zero column `first[i]` up to the diagonal. Cholesky
//! factorisation never fills outside the envelope, so it costs Σᵢ wᵢ² for row widths wᵢ; so
//! does the *selected inverse* — the entries of A⁻¹ inside the envelope, which hold every
//! marginal variance — by Takahashi's recursion (Takahashi, Fagan and Chen 1973; Erisman and
//! Tinney, "On computing certain elements of the inverse of a sparse matrix", CACM 1975).
//!
//! A 1-D pose graph with landmarks, its variables ordered by their position along the pipe,
//! has a narrow envelope: each factor joins a pose to the poses and landmarks within sensing
//! range of it. Cost and memory then grow linearly with the length of the survey.

use crate::numeric::dot;

/// A symmetric matrix by its lower envelope: row i holds columns `first[i]..=i`.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    first: Vec<usize>,
    start: Vec<usize>,
    values: Vec<f64>,
}

impl Envelope {
    /// A zero matrix with row i starting at column `first[i]` (≤ i).
    pub fn zeros(first: Vec<usize>) -> Self {
        let mut start = Vec::with_capacity(first.len() + 1);
        let mut total = 0;
        for (i, &f) in first.iter().enumerate() {
            debug_assert!(f <= i, "the envelope of row {i} starts after its diagonal");
            start.push(total);
            total += i - f.min(i) + 1;
        }
        start.push(total);
        Self { first, start, values: vec![0.0; total] }
    }

    /// Size.
    pub fn n(&self) -> usize {
        self.first.len()
    }

    /// Stored entries (the cost of a factorisation grows with their squares per row).
    pub fn stored(&self) -> usize {
        self.values.len()
    }

    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let (hi, lo) = if i >= j { (i, j) } else { (j, i) };
        (lo >= self.first[hi]).then(|| self.start[hi] + lo - self.first[hi])
    }

    /// A(i, j) (0 outside the envelope).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.index(i, j).map_or(0.0, |k| self.values[k])
    }

    /// Adds v to A(i, j) (and A(j, i)). The entry must lie inside the envelope: an invariant
    /// of how the caller sized it.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self.index(i, j).expect("entry inside the envelope the caller sized");
        self.values[k] += v;
    }

    /// The Cholesky factor L (A = L·Lᵀ) in the same envelope; None if A is not positive
    /// definite (a variable no factor determines).
    pub fn cholesky(&self) -> Option<Envelope> {
        let n = self.n();
        let mut l = Envelope { first: self.first.clone(), start: self.start.clone(), values: vec![0.0; self.values.len()] };
        for i in 0..n {
            let fi = self.first[i];
            for j in fi..=i {
                let fj = self.first[j].max(fi);
                let (ri, rj) = (l.start[i] + fj - fi, l.start[j] + fj - self.first[j]);
                let dot = dot(&l.values[ri..ri + (j - fj)], &l.values[rj..rj + (j - fj)]);
                let s = self.values[self.start[i] + j - fi] - dot;
                if i == j {
                    if !(s > 0.0 && s.is_finite()) {
                        return None;
                    }
                    l.values[l.start[i] + i - fi] = s.sqrt();
                } else {
                    let d = l.values[l.start[j] + j - self.first[j]];
                    l.values[l.start[i] + j - fi] = s / d;
                }
            }
        }
        Some(l)
    }

    /// Solves L·Lᵀ·x = rhs with `self` a Cholesky factor.
    pub fn cholesky_solve(&self, rhs: &[f64]) -> Vec<f64> {
        let n = self.n();
        let mut y = rhs.to_vec();
        for i in 0..n {
            let fi = self.first[i];
            let row = &self.values[self.start[i]..self.start[i + 1]];
            let s = dot(&row[..i - fi], &y[fi..i]);
            y[i] = (y[i] - s) / row[i - fi];
        }
        for i in (0..n).rev() {
            let fi = self.first[i];
            let row = &self.values[self.start[i]..self.start[i + 1]];
            y[i] /= row[i - fi];
            let yi = y[i];
            for (k, a) in row[..i - fi].iter().enumerate() {
                y[fi + k] -= a * yi;
            }
        }
        y
    }

    /// The selected inverse of L·Lᵀ (`self` a Cholesky factor): the entries of the inverse
    /// inside the envelope, in the same layout. The diagonal holds the marginal variances.
    ///
    /// Takahashi's recursion, for i from the last row up: with struct(i) the rows k > i whose
    /// envelope reaches column i, Z_ij = δ_ij/L_ii² − (1/L_ii)·Σ_{k ∈ struct(i)} L_ki·Z_kj for
    /// j ∈ {i} ∪ struct(i). Every Z_kj it needs lies inside the envelope.
    pub fn selected_inverse(&self) -> Envelope {
        let n = self.n();
        let mut z = Envelope { first: self.first.clone(), start: self.start.clone(), values: vec![0.0; self.values.len()] };
        // struct(i): rows below i whose envelope reaches column i, found from `first`.
        let mut below: Vec<Vec<usize>> = vec![Vec::new(); n];
        for k in 0..n {
            for b in &mut below[self.first[k]..k] {
                b.push(k);
            }
        }
        for i in (0..n).rev() {
            let lii = self.get(i, i);
            let s = &below[i];
            // Off-diagonal entries Z_ji for j ∈ struct(i), then the diagonal.
            for &j in s.iter().rev() {
                let sum: f64 = s.iter().map(|&k| self.get(k, i) * z.get(k, j)).sum();
                let v = -sum / lii;
                let idx = z.index(j, i).expect("struct(i) lies inside the envelope");
                z.values[idx] = v;
            }
            let sum: f64 = s.iter().map(|&k| self.get(k, i) * z.get(k, i)).sum();
            let idx = z.index(i, i).expect("the diagonal is inside the envelope");
            z.values[idx] = 1.0 / (lii * lii) - sum / lii;
        }
        z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rnd(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5
    }

    /// A random SPD matrix with an irregular envelope, and its dense copy.
    fn random(n: usize, seed: u64) -> (Envelope, Vec<Vec<f64>>) {
        let mut s = seed;
        let first: Vec<usize> = (0..n).map(|i| i.saturating_sub(1 + (((rnd(&mut s) + 0.5) * 6.0) as usize))).collect();
        let mut a = Envelope::zeros(first.clone());
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in first[i]..i {
                // Leave some entries inside the envelope zero, as real factor graphs do.
                if rnd(&mut s) > -0.2 {
                    let v = rnd(&mut s);
                    a.add(i, j, v);
                    dense[i][j] += v;
                    dense[j][i] += v;
                }
            }
            a.add(i, i, 5.0);
            dense[i][i] += 5.0;
        }
        (a, dense)
    }

    /// Dense inverse by Gauss–Jordan elimination.
    fn dense_inverse(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = a.len();
        let mut m: Vec<Vec<f64>> =
            a.iter().enumerate().map(|(i, r)| r.iter().copied().chain((0..n).map(|j| (i == j) as u8 as f64)).collect()).collect();
        for c in 0..n {
            let p = m[c][c];
            for v in &mut m[c] {
                *v /= p;
            }
            for r in 0..n {
                if r != c {
                    let f = m[r][c];
                    let pivot_row = m[c].clone();
                    for (v, pv) in m[r].iter_mut().zip(&pivot_row) {
                        *v -= f * pv;
                    }
                }
            }
        }
        m.into_iter().map(|r| r[n..].to_vec()).collect()
    }

    #[test]
    fn solve_and_selected_inverse_match_a_dense_inverse() {
        for seed in [1, 2, 3] {
            let n = 35;
            let (a, dense) = random(n, seed);
            let l = a.cholesky().unwrap();
            let inv = dense_inverse(&dense);
            let mut s = seed + 100;
            let rhs: Vec<f64> = (0..n).map(|_| rnd(&mut s)).collect();
            let x = l.cholesky_solve(&rhs);
            for i in 0..n {
                let want: f64 = (0..n).map(|j| inv[i][j] * rhs[j]).sum();
                assert!((x[i] - want).abs() < 1e-10, "solve, row {i}");
            }
            let z = l.selected_inverse();
            for i in 0..n {
                for j in a.first[i]..=i {
                    assert!((z.get(i, j) - inv[i][j]).abs() < 1e-10, "Z({i},{j}) = {} vs {}", z.get(i, j), inv[i][j]);
                }
            }
        }
    }

    #[test]
    fn an_undetermined_variable_is_not_positive_definite() {
        let mut a = Envelope::zeros(vec![0, 0]);
        a.add(0, 0, 1.0);
        assert!(a.cholesky().is_none());
        a.add(1, 1, 1.0);
        assert!(a.cholesky().is_some());
    }
}
