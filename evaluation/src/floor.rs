//! The known-assignment floor: how close to the truth a localizer could come on a
//! measurement-level survey were the source of every echo known — the yardstick the journal
//! protocol's median errors are measured against.
//!
//! With the association given, the problem is linear. The unknowns are the poses x₁…x_{T−1}
//! (x₀ is the known start), every feature's position m_k and every lateral's length l_k. Each
//! echo from feature k at pose t is one equation, s·(m_k − x_t) = ξ for its direct echo and
//! s·(m_k − x_t) + l_k = ξ for its lateral's far end (s = ±1, the side the feature truly lies
//! on: the side is part of the association), with σz; each odometry step is
//! x_t − x_{t−1} = u_t with σu. Static echoes do not depend on the pose and false positives
//! come from nowhere: neither enters. The weighted least-squares solution is the
//! maximum-likelihood estimate under the simulator's Gaussian noise, so no estimator that
//! must also find the association can do better on average.

use localize::measurement_model::{PipeMap, SAME_M};
use nalgebra::{DMatrix, DVector};
use sim::robot::measurements::MeasurementRun;
use std::collections::BTreeMap;

/// Where a noise-free echo distance `d` heard at `x` comes from on `map`: the feature's index
/// and whether it is that feature's lateral far end; `None` for a static echo.
fn source_of(map: &PipeMap, x: f64, d: f64) -> Option<(usize, bool)> {
    let features = || map.positions_m.iter().zip(&map.lateral_lengths_m).enumerate();
    features()
        .find(|(_, (m, _))| ((*m - x).abs() - d).abs() < SAME_M)
        .map(|(k, _)| (k, false))
        .or_else(|| features().find(|(_, (m, l))| **l > 0.0 && ((*m - x).abs() + *l - d).abs() < SAME_M).map(|(k, _)| (k, true)))
}

/// The least-squares estimate of every pose of `run` from its echoes with their true sources
/// (`MeasurementRun::sources`) and its odometry, weighed with `sigma_z_m` and `sigma_u_m`.
/// Only the features and lengths some echo involves are unknowns. The normal equations are
/// solved by Cholesky; should the data leave a direction free (a lateral whose far end was
/// heard but never its junction), by the SVD's minimum-norm solution, which leaves the poses
/// (fixed by odometry alone) as they are.
pub fn known_assignment_estimate(run: &MeasurementRun, sigma_z_m: f64, sigma_u_m: f64) -> Vec<f64> {
    let truth = &run.trajectory.positions_m;
    let n = truth.len();
    // Each echo with a first-order source: (pose, ξ, feature, far end).
    let heard: Vec<(usize, f64, usize, bool)> = run
        .echoes
        .iter()
        .zip(&run.sources)
        .enumerate()
        .flat_map(|(t, (echoes, sources))| echoes.iter().zip(sources).map(move |(&xi, src)| (t, xi, *src)))
        .filter_map(|(t, xi, src)| src.and_then(|d| source_of(&run.map, truth[t], d)).map(|(f, far)| (t, xi, f, far)))
        .collect();
    // Columns: x₁…x_{T−1}, then each heard feature's m, then each heard far end's l.
    let mut column: BTreeMap<(usize, bool), usize> = BTreeMap::new();
    for &(_, _, f, far) in &heard {
        for key in [(f, false), (f, true)].into_iter().take(if far { 2 } else { 1 }) {
            let next = n - 1 + column.len();
            column.entry(key).or_insert(next);
        }
    }
    let cols = n - 1 + column.len();
    let pose = |t: usize| t - 1;
    let mut normal = DMatrix::<f64>::zeros(cols, cols);
    let mut rhs = DVector::<f64>::zeros(cols);
    // One equation Σ a_j θ_j = b with weight w: its outer product into the normal equations.
    let mut add = |terms: &[(usize, f64)], b: f64, w: f64| {
        for &(i, ai) in terms {
            rhs[i] += w * ai * b;
            for &(j, aj) in terms {
                normal[(i, j)] += w * ai * aj;
            }
        }
    };
    let (wz, wu) = (sigma_z_m.powi(-2), sigma_u_m.powi(-2));
    for t in 1..n {
        let mut terms = vec![(pose(t), 1.0)];
        let mut b = run.trajectory.odometry_m[t - 1];
        if t > 1 {
            terms.push((pose(t - 1), -1.0));
        } else {
            b += truth[0];
        }
        add(&terms, b, wu);
    }
    for &(t, xi, f, far) in &heard {
        let s = (run.map.positions_m[f] - truth[t]).signum();
        let mut terms = vec![(column[&(f, false)], s)];
        let mut b = xi;
        if t > 0 {
            terms.push((pose(t), -s));
        } else {
            b += s * truth[0];
        }
        if far {
            terms.push((column[&(f, true)], 1.0));
        }
        add(&terms, b, wz);
    }
    let theta = match normal.clone().cholesky() {
        Some(c) => c.solve(&rhs),
        None => normal.svd(true, true).solve(&rhs, 1e-12).expect("the SVD was computed with both factors"),
    };
    std::iter::once(truth[0]).chain((1..n).map(|t| theta[pose(t)])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::limits::Limits;
    use sim::robot::measurements::{MeasurementSettings, simulate};

    fn long_map() -> PipeMap {
        PipeMap::new(vec![0.0, 11.0, 24.5, 38.0, 52.5, 64.0, 75.0], vec![0.0, 2.0, 3.5, 1.5, 5.0, 2.5, 0.0])
    }

    #[test]
    fn noise_free_echoes_with_their_sources_give_the_true_trajectory_whatever_the_odometry() {
        let s = MeasurementSettings { sigma_z_m: 0.0, sigma_u_m: 1.0, theta_fp: 3, theta_fn: 1, ..MeasurementSettings::default() };
        let run = simulate(&long_map(), &s.check(75.0, &Limits::default()).unwrap(), 5, 0);
        let odometry_error =
            run.trajectory.odometry_m.iter().zip(run.trajectory.positions_m.windows(2)).map(|(u, w)| (u - (w[1] - w[0])).abs());
        assert!(odometry_error.fold(0.0, f64::max) > 0.3, "the odometry is noisy");
        // Echoes a thousand times surer than odometry: the estimate is the truth.
        let est = known_assignment_estimate(&run, 1e-3, 1.0);
        for (e, x) in est.iter().zip(&run.trajectory.positions_m) {
            assert!((e - x).abs() < 1e-4, "{e} vs {x}");
        }
    }

    #[test]
    fn without_echoes_the_estimate_is_dead_reckoning() {
        let s = MeasurementSettings { sigma_u_m: 1.0, ..MeasurementSettings::default() };
        let mut run = simulate(&long_map(), &s.check(75.0, &Limits::default()).unwrap(), 5, 1);
        run.echoes.iter_mut().for_each(Vec::clear);
        run.sources.iter_mut().for_each(Vec::clear);
        // No feature is heard, so every feature column is free: the poses are odometry's.
        let est = known_assignment_estimate(&run, 0.1, 1.0);
        let mut dead = run.trajectory.positions_m[0];
        for (t, e) in est.iter().enumerate() {
            if t > 0 {
                dead += run.trajectory.odometry_m[t - 1];
            }
            assert!((e - dead).abs() < 1e-9, "pose {t}: {e} vs {dead}");
        }
    }

    #[test]
    fn each_noise_free_echo_is_traced_to_its_feature_or_left_as_a_static() {
        let map = long_map();
        // At x = 30: the junction at 24.5 lies 5.5 behind, its far end 5.5 + 3.5 = 9.0 away.
        assert_eq!(source_of(&map, 30.0, 5.5), Some((2, false)));
        assert_eq!(source_of(&map, 30.0, 9.0), Some((2, true)));
        // The static between the features at 24.5 and 38 is neither.
        assert_eq!(source_of(&map, 30.0, 13.5), None);
    }
}
