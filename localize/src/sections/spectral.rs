//! Spectral graph partitioning (Algorithm 2, last step): graph Laplacian, Fiedler vector, and a
//! contiguous bisection at the largest jump of the Fiedler vector.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// L = D − W for a symmetric adjacency W (diagonal ignored).
pub fn laplacian(w: &DMatrix<f64>) -> DMatrix<f64> {
    let n = w.nrows();
    let mut l = -w.clone();
    for i in 0..n {
        l[(i, i)] = 0.0;
        let d: f64 = (0..n).filter(|&j| j != i).map(|j| w[(i, j)]).sum();
        l[(i, i)] = d;
    }
    l
}

/// The Fiedler vector: the eigenvector of the second-smallest eigenvalue of L, and λ₂.
/// The sign is fixed so that the first entry is ≤ 0 (eigenvectors have no sign of their own).
pub fn fiedler(w: &DMatrix<f64>) -> Option<(f64, DVector<f64>)> {
    let n = w.nrows();
    if n < 2 {
        return None;
    }
    let eig = SymmetricEigen::new(laplacian(w));
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let k = order[1];
    let mut v = eig.eigenvectors.column(k).into_owned();
    if v[0] > 0.0 {
        v = -v;
    }
    Some((eig.eigenvalues[k], v))
}

/// Normalised cut of splitting 0..n at `b` (A = 0..b, B = b..n): cut/assoc(A) + cut/assoc(B).
pub fn normalised_cut(w: &DMatrix<f64>, b: usize) -> f64 {
    let n = w.nrows();
    let (mut cut, mut assoc_a, mut assoc_b) = (0.0, 0.0, 0.0);
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            let v = w[(i, j)];
            if i < b {
                assoc_a += v;
                if j >= b {
                    cut += v;
                }
            } else {
                assoc_b += v;
            }
        }
    }
    if assoc_a <= 0.0 || assoc_b <= 0.0 {
        return 2.0;
    }
    cut / assoc_a + cut / assoc_b
}

/// The best contiguous split of a range by its Fiedler vector: the index b (1..n) after the
/// largest |Δv|, with at least `min_len` poses on each side.
pub fn fiedler_split(w: &DMatrix<f64>, min_len: usize) -> Option<usize> {
    let n = w.nrows();
    if n < 2 * min_len.max(1) {
        return None;
    }
    let (_, v) = fiedler(w)?;
    (min_len.max(1)..=n - min_len.max(1)).max_by(|&a, &b| (v[a] - v[a - 1]).abs().total_cmp(&(v[b] - v[b - 1]).abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cyclic Jacobi eigenvalue iteration: a brute-force oracle independent of nalgebra.
    fn jacobi(mut a: Vec<Vec<f64>>) -> (Vec<f64>, Vec<Vec<f64>>) {
        let n = a.len();
        let mut v: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect();
        for _ in 0..100 {
            let off: f64 = (0..n).flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j))).map(|(i, j)| a[i][j] * a[i][j]).sum();
            if off < 1e-22 {
                break;
            }
            for p in 0..n {
                for q in p + 1..n {
                    if a[p][q].abs() < 1e-300 {
                        continue;
                    }
                    let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let t = if theta == 0.0 { 1.0 } else { t };
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for k in 0..n {
                        let (akp, akq) = (a[k][p], a[k][q]);
                        a[k][p] = c * akp - s * akq;
                        a[k][q] = s * akp + c * akq;
                    }
                    for k in 0..n {
                        let (apk, aqk) = (a[p][k], a[q][k]);
                        a[p][k] = c * apk - s * aqk;
                        a[q][k] = s * apk + c * aqk;
                    }
                    for row in v.iter_mut() {
                        let (vp, vq) = (row[p], row[q]);
                        row[p] = c * vp - s * vq;
                        row[q] = s * vp + c * vq;
                    }
                }
            }
        }
        ((0..n).map(|i| a[i][i]).collect(), v)
    }

    fn three_blocks() -> DMatrix<f64> {
        // Poses 0–3, 4–8, 9–11 strongly linked within, weakly across.
        let n = 12;
        let block = |i: usize| {
            if i < 4 {
                0
            } else if i < 9 {
                1
            } else {
                2
            }
        };
        DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                0.0
            } else if block(i) == block(j) {
                0.9
            } else {
                0.02 + 0.001 * (i + j) as f64
            }
        })
    }

    #[test]
    fn fiedler_vector_matches_a_brute_force_eigen_decomposition() {
        let w = three_blocks();
        let l = laplacian(&w);
        let n = l.nrows();
        let (vals, vecs) = jacobi((0..n).map(|i| (0..n).map(|j| l[(i, j)]).collect()).collect());
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        let (lambda, v) = fiedler(&w).unwrap();
        assert!((lambda - vals[order[1]]).abs() < 1e-9, "{lambda} vs {}", vals[order[1]]);
        assert!(vals[order[0]].abs() < 1e-9);
        let oracle: Vec<f64> = (0..n).map(|i| vecs[i][order[1]]).collect();
        let sign = if oracle[0] > 0.0 { -1.0 } else { 1.0 };
        for i in 0..n {
            assert!((v[i] - sign * oracle[i]).abs() < 1e-6, "{i}: {} vs {}", v[i], sign * oracle[i]);
        }
    }

    #[test]
    fn the_split_falls_between_blocks_and_cuts_are_small_there() {
        let w = three_blocks();
        let b = fiedler_split(&w, 2).unwrap();
        assert!(b == 4 || b == 9, "{b}");
        assert!(normalised_cut(&w, 4) < 0.2);
        assert!(normalised_cut(&w, 6) > 0.5);
    }
}
