//! Scattering matrices of the elements of a pipe network, in the plane-wave limit.
//!
//! Every node and every feature along a pipe is a scatterer with one port per pipe segment
//! that meets it. A pressure wave arriving on port i leaves on port j with the factor S_ij(f):
//! S_ii is the reflection coefficient seen from port i, S_ij (j ≠ i) a transmission. Waves are
//! pressure waves with e^{jωt} time convention (docs/physics.md §2).
//!
//! Each entry also has a *nominal* real gain used to label arrivals and to prune weak paths,
//! and an optional *bulk delay* (an end correction) that is added to the path's delay so that
//! the remaining response is close to real.

use crate::network::reflection::Reflection;
use rustfft::num_complex::Complex64;

/// Effective length of a bend's inertance as a share of the pipe diameter.
pub const BEND_EFFECTIVE_LENGTH_PER_DIAMETER: f64 = 0.05;

/// End correction of an unflanged open pipe end, δ = 0.6133·a (Levine & Schwinger 1948).
pub const UNFLANGED_END_CORRECTION: f64 = 0.6133;
/// End correction of a flanged open end, δ = 0.8216·a, also used for a pipe entering a manhole.
pub const FLANGED_END_CORRECTION: f64 = 0.8216;

/// |R| of an unflanged open end as a function of ka: the rational fit of Silva et al.,
/// JSV 322:255 (2009), |R| = (1 + 0.2ka − 0.084(ka)²)/(1 + 0.2ka + 0.416(ka)²), clamped at 0.
/// Its low-frequency limit 1 − (ka)²/2 is the Levine–Schwinger result (tested).
pub fn unflanged_open_end_magnitude(ka: f64) -> f64 {
    let num = 1.0 + 0.2 * ka - 0.084 * ka * ka;
    let den = 1.0 + 0.2 * ka + 0.416 * ka * ka;
    (num / den).max(0.0)
}

/// |R| of a flanged open end: the long-wave form e^{−(ka)²} (Levine 1953: A = exp(−2k²σ/Ω),
/// σ = πa², Ω = 2π). An approximation valid for ka ≲ 1, i.e. in the plane-wave band.
pub fn flanged_open_end_magnitude(ka: f64) -> f64 {
    (-(ka * ka)).exp()
}

/// Reflection and transmission (R, T) of a reduced-area segment with m = S/S_b at kl (complex
/// for a damped frequency), referenced at its centre (see [`Scatter::Segment`]).
fn segment_two_port(m: f64, kl: Complex64) -> (Complex64, Complex64) {
    let j = Complex64::new(0.0, 1.0);
    let (sin, cos) = (kl.sin(), kl.cos());
    let centre = (cos + j * sin) / (2.0 * cos + j * (m + 1.0 / m) * sin);
    (j * (m - 1.0 / m) * sin * centre, 2.0 * centre)
}

/// A segment's reflection as its faces' echoes, centre-referenced (the series behind the
/// path renderer's face-by-face kernels): the near face's r = (m − 1)/(m + 1), l/c early, then
/// the far face's −(1 − r²)·r^{2n+1}, (2n + 1)·l/c late, n = 0, 1, … (each further term one
/// more round trip inside the segment). Returns (delay shift in s, amplitude) of the near face
/// and of the far-face terms while they stay at least `floor` strong, at most `max_terms` in all.
pub fn segment_face_series(m: f64, length_m: f64, c: f64, floor: f64, max_terms: usize) -> Vec<(f64, f64)> {
    let r = (m - 1.0) / (m + 1.0);
    let tau = length_m / c;
    let mut out = vec![(-tau, r)];
    let mut a = -(1.0 - r * r) * r;
    let mut n = 0;
    while a.abs() >= floor && out.len() < max_terms {
        out.push(((2 * n + 1) as f64 * tau, a));
        a *= r * r;
        n += 1;
    }
    out
}

/// The two main ports of a three-port junction whose side branch is port `side`.
pub(crate) fn main_ports(side: usize) -> [usize; 2] {
    match side {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    }
}

/// Solves A·X = B in place for 3 × 3 complex matrices (Gaussian elimination with partial
/// pivoting): on return `b` holds X. A T-joint's matrix is far from singular (its last row is
/// the port areas).
fn solve3(a: &mut [[Complex64; 3]; 3], b: &mut [[Complex64; 3]; 3]) {
    for col in 0..3 {
        let pivot = (col..3).max_by(|&x, &y| a[x][col].norm().total_cmp(&a[y][col].norm())).unwrap_or(col);
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            for c in 0..3 {
                let (ac, bc) = (a[col][c], b[col][c]);
                a[row][c] -= f * ac;
                b[row][c] -= f * bc;
            }
        }
    }
    for col in (0..3).rev() {
        let mut x = b[col];
        for k in col + 1..3 {
            for (v, &bk) in x.iter_mut().zip(&b[k]) {
                *v -= a[col][k] * bk;
            }
        }
        b[col] = x.map(|v| v / a[col][col]);
    }
}

/// The end corrections (t_s, t_a) in m of a T-joint whose side branch of radius `side_radius_m`
/// meets a main of radius `main_radius_m`: Dubos et al. (1999), eqs. for the shunt and series
/// masses, with δ = b/a ≤ 1 (a wider side branch is clamped to δ = 1):
/// t_s = b(0.82 − 0.193δ − 1.09δ² + 1.27δ³ − 0.71δ⁴), t_a = b(−0.37 + 0.087δ)δ².
pub fn t_joint_lengths(main_radius_m: f64, side_radius_m: f64) -> (f64, f64) {
    let b = side_radius_m;
    let d = (side_radius_m / main_radius_m).min(1.0);
    let t_s = b * (0.82 - 0.193 * d - 1.09 * d * d + 1.27 * d.powi(3) - 0.71 * d.powi(4));
    let t_a = b * (-0.37 + 0.087 * d) * d * d;
    (t_s, t_a)
}

/// The physical model of one scatterer.
#[derive(Debug, Clone)]
pub enum Scatter {
    /// Parallel junction of pipes with areas `areas_m2`, plus an optional shunt branch of area
    /// `shunt_area_m2` (a manhole shaft; 0 for a plain junction). Pressure continuity and
    /// conservation of volume velocity give a common junction pressure, so a wave arriving on
    /// port i leaves on port j with 2S_i/S_Σ − δ_ij, S_Σ = ΣS_k + S_shunt (J. O. Smith, PASP,
    /// "Loaded junctions"; R₀ = (S₀ − ΣS_k)/(S₀ + ΣS_k), T₀ = 2S₀/ΣS). Frequency independent.
    /// `reflection_delay_s` is an end correction added to reflections (manholes only).
    Junction {
        /// Cross-section area of each port's pipe.
        areas_m2: Vec<f64>,
        /// Area of the shunt branch.
        shunt_area_m2: f64,
        /// Bulk delay of each port's reflection.
        reflection_delay_s: Vec<f64>,
    },
    /// A T-joint of three pipes with the junction's acoustic masses (Dubos et al. 1999): the
    /// plane-wave junction plus a shunt inertance on the side branch and a (negative) series
    /// inertance along the main, as end corrections t_s and t_a (docs/physics.md §2). With
    /// volume flows U into the junction, p_main,i − p_side = jω(m_ii U_1 + m_i≠ U_2), m₁₁ = m_s +
    /// m_a/4, m₁₂ = m_s − m_a/4, m_s = ρt_s/S_side, m_a = ρt_a/S_main. Lossless and reciprocal;
    /// at low frequency the plane-wave junction.
    TJoint {
        /// Cross-section area of each port's pipe.
        areas_m2: Vec<f64>,
        /// The port of the side branch; the other two are the main.
        side: usize,
        /// t_s in m.
        shunt_length_m: f64,
        /// t_a in m (negative for a T).
        series_length_m: f64,
    },
    /// A rigid closed end, R = +1.
    ClosedEnd,
    /// An open end of radius `radius_m`: R = −|R(ka)|·e^{−2jkδ}; the e^{−2jkδ} is a bulk delay.
    OpenEnd {
        /// Pipe radius.
        radius_m: f64,
        /// Flanged or unflanged.
        flanged: bool,
    },
    /// A short segment of reduced area (blockage, or a joint's lip) of axial length `length_m`
    /// and area ratio m = S/S_b, as a closed-form two-port referenced at its centre
    /// (docs/physics.md §2):
    /// D = 2cos(kl) + j(m + 1/m)sin(kl), R = j(m − 1/m)sin(kl)/D·e^{jkl}, T = 2/D·e^{jkl}.
    /// The e^{jkl} moves the reference planes from the faces to the centre.
    Segment {
        /// m = S/S_b ≥ 1.
        area_ratio: f64,
        /// Axial length in m.
        length_m: f64,
    },
    /// A series inertance of effective length `effective_length_m` between two equal pipes (a
    /// bend): Z_s/Z_c = jkl, R = jkl/(2 + jkl), T = 2/(2 + jkl). Lossless: |R|² + |T|² = 1.
    /// Below the first cut-on a bend is nearly transparent (Miles 1947; Cummings 1974).
    Inertance {
        /// l_eff in m.
        effective_length_m: f64,
    },
    /// A user override: S_ii = R(f) on every port; every other port gets the same transmission
    /// T = min(1 − |R|, √((1 − |R|²)/Σ_{k≠i}(S_k/S_i))). For a two-port of equal areas this is
    /// the lumped-element relation T = 1 − |R| (a shunt or series element); for an equal T
    /// with R = −1/3 it gives the junction's 2/3. The minimum keeps the element passive
    /// (|R|² + Σ(S_k/S_i)T² ≤ 1) whatever R the user gives.
    Override {
        /// The coefficient.
        reflection: Reflection,
        /// Port areas.
        areas_m2: Vec<f64>,
    },
}

impl Scatter {
    /// Number of ports.
    pub fn ports(&self) -> usize {
        match self {
            Scatter::Junction { areas_m2, .. } | Scatter::Override { areas_m2, .. } | Scatter::TJoint { areas_m2, .. } => areas_m2.len(),
            Scatter::ClosedEnd | Scatter::OpenEnd { .. } => 1,
            Scatter::Segment { .. } | Scatter::Inertance { .. } => 2,
        }
    }

    /// True when no entry depends on frequency (it is then [`Scatter::constant`]).
    pub fn is_constant(&self) -> bool {
        matches!(self, Scatter::Junction { .. } | Scatter::ClosedEnd | Scatter::Override { reflection: Reflection::Constant(_), .. })
    }

    /// The value of a frequency-independent entry ([`Scatter::is_constant`]): its value at zero
    /// frequency, where the wavenumber is zero whatever the medium.
    pub fn constant(&self, i: usize, j: usize) -> f64 {
        self.entry(i, j, 0.0, 0.0).re
    }

    /// S_ij at `frequency_hz` (bulk delay excluded), for speed of sound `c`.
    pub fn response(&self, i: usize, j: usize, frequency_hz: f64, c: f64) -> Complex64 {
        self.entry(i, j, frequency_hz, 2.0 * std::f64::consts::PI * frequency_hz / c)
    }

    /// S_ij at `frequency_hz` and wavenumber `k` (tables are given by frequency, the rest by k).
    fn entry(&self, i: usize, j: usize, frequency_hz: f64, k: f64) -> Complex64 {
        match self {
            Scatter::Junction { areas_m2, shunt_area_m2, .. } => {
                let total: f64 = areas_m2.iter().sum::<f64>() + shunt_area_m2;
                let s = 2.0 * areas_m2[i] / total - if i == j { 1.0 } else { 0.0 };
                Complex64::new(s, 0.0)
            }
            Scatter::TJoint { areas_m2, side, shunt_length_m, series_length_m } => {
                Self::t_joint_matrix(areas_m2, *side, *shunt_length_m, *series_length_m, Complex64::new(k, 0.0))[i][j]
            }
            Scatter::ClosedEnd => Complex64::new(1.0, 0.0),
            Scatter::OpenEnd { radius_m, flanged } => {
                let ka = k * radius_m;
                let mag = if *flanged { flanged_open_end_magnitude(ka) } else { unflanged_open_end_magnitude(ka) };
                Complex64::new(-mag, 0.0)
            }
            Scatter::Segment { area_ratio, length_m } => {
                let (r, t) = segment_two_port(*area_ratio, Complex64::new(k * length_m, 0.0));
                if i == j { r } else { t }
            }
            Scatter::Inertance { effective_length_m } => {
                let z = Complex64::new(0.0, k * effective_length_m);
                if i == j { z / (z + 2.0) } else { Complex64::new(2.0, 0.0) / (z + 2.0) }
            }
            Scatter::Override { reflection, areas_m2 } => {
                let r = reflection.eval(frequency_hz);
                if i == j {
                    r
                } else {
                    let others: f64 = areas_m2.iter().enumerate().filter(|&(n, _)| n != i).map(|(_, a)| a / areas_m2[i]).sum();
                    let passive = ((1.0 - r.norm_sqr()) / others).sqrt();
                    Complex64::new((1.0 - r.norm()).min(passive), 0.0)
                }
            }
        }
    }

    /// The whole matrix at the complex frequency ω − jσ (ω = 2π·`frequency_hz`, σ =
    /// `damping_per_s`; bulk delays excluded), row-major: `out[i·n + j]` = S_ij, computed once
    /// per element (the exact solver's per-bin hot path). Segments and inertances, whose
    /// responses are analytic in the wavenumber, are evaluated at k̃ = (ω − jσ)/c, so that their
    /// internal delays are damped like the pipes' (the solver's time-aliasing guard); open ends
    /// and tables, given by magnitude, at the real frequency. At σ = 0 the values of
    /// [`Scatter::response`].
    pub fn responses(&self, frequency_hz: f64, damping_per_s: f64, c: f64, out: &mut [Complex64]) {
        let n = self.ports();
        let k = Complex64::new(2.0 * std::f64::consts::PI * frequency_hz, -damping_per_s) / c;
        match self {
            Scatter::Segment { area_ratio, length_m } => {
                let (r, t) = segment_two_port(*area_ratio, k * length_m);
                out[..4].copy_from_slice(&[r, t, t, r]);
            }
            Scatter::Inertance { effective_length_m } => {
                let z = Complex64::new(0.0, 1.0) * k * effective_length_m;
                let (r, t) = (z / (z + 2.0), 2.0 / (z + 2.0));
                out[..4].copy_from_slice(&[r, t, t, r]);
            }
            Scatter::TJoint { areas_m2, side, shunt_length_m, series_length_m } => {
                let matrix = Self::t_joint_matrix(areas_m2, *side, *shunt_length_m, *series_length_m, k);
                for (row, x) in matrix.iter().zip(out.chunks_mut(3)) {
                    x[..3].copy_from_slice(row);
                }
            }
            _ => {
                for (e, x) in out.iter_mut().enumerate().take(n * n) {
                    *x = self.response(e / n, e % n, frequency_hz, c);
                }
            }
        }
    }

    /// S_ij of a [`Scatter::TJoint`] at the (complex) wavenumber k, as `[i][j]`: the pressures
    /// p at the three ports for a unit wave arriving on each port in turn, from the junction's
    /// three equations (the two mass relations and the conservation of volume flow, with
    /// U_i = S_i(2a_i − p_i)/ρc), less the arriving wave. Analytic in k, so the exact solver can
    /// evaluate it at its damped frequencies.
    fn t_joint_matrix(areas_m2: &[f64], side: usize, shunt_length_m: f64, series_length_m: f64, k: Complex64) -> [[Complex64; 3]; 3] {
        let (s, [p, q]) = (side, main_ports(side));
        let y = |i: usize| Complex64::new(areas_m2[i], 0.0);
        let main_area = areas_m2[p].max(areas_m2[q]);
        let m_s = shunt_length_m / areas_m2[s];
        let m_a = series_length_m / main_area;
        let jk = Complex64::new(0.0, 1.0) * k;
        let (m11, m12) = (jk * (m_s + m_a / 4.0), jk * (m_s - m_a / 4.0));
        let zero = Complex64::new(0.0, 0.0);
        let one = Complex64::new(1.0, 0.0);
        // Rows: the mass relations of the main ports, then flow conservation; columns p, q, s.
        let mut a = [[one + m11 * y(p), m12 * y(q), -one], [m12 * y(p), one + m11 * y(q), -one], [y(p), y(q), y(s)]];
        let mut b =
            [[m11 * y(p) * 2.0, m12 * y(q) * 2.0, zero], [m12 * y(p) * 2.0, m11 * y(q) * 2.0, zero], [y(p) * 2.0, y(q) * 2.0, y(s) * 2.0]];
        solve3(&mut a, &mut b);
        // b now holds the port pressures (rows p, q, s) for a unit wave on each column.
        let order = [p, q, s];
        let mut out = [[zero; 3]; 3];
        for (col, &i) in order.iter().enumerate() {
            for (row, &j) in order.iter().enumerate() {
                out[i][j] = b[row][col] - if i == j { one } else { zero };
            }
        }
        out
    }

    /// Bulk delay in s added to a path for the entry (i, j): the end correction 2δ/c of open
    /// ends and of pipes entering a manhole.
    pub fn bulk_delay_s(&self, i: usize, j: usize, c: f64) -> f64 {
        match self {
            Scatter::OpenEnd { radius_m, flanged } => {
                let delta = if *flanged { FLANGED_END_CORRECTION } else { UNFLANGED_END_CORRECTION } * radius_m;
                2.0 * delta / c
            }
            Scatter::Junction { reflection_delay_s, .. } if i == j => reflection_delay_s[i],
            _ => 0.0,
        }
    }

    /// The real gain used to label an arrival and to prune weak paths: the entry at the
    /// reference frequency where it is (nearly) real, else its magnitude with the sign of the
    /// time-domain first echo (a blockage's first echo is (S − S_b)/(S + S_b) > 0).
    pub fn nominal(&self, i: usize, j: usize, reference_hz: f64, c: f64) -> f64 {
        match self {
            Scatter::Segment { area_ratio: m, .. } if i == j => (m - 1.0) / (m + 1.0),
            Scatter::Segment { .. } | Scatter::Inertance { .. } => self.response(i, j, reference_hz, c).norm(),
            _ => {
                let r = self.response(i, j, reference_hz, c);
                if r.re < 0.0 { -r.norm() } else { r.norm() }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(d: f64) -> f64 {
        std::f64::consts::PI * d * d / 4.0
    }

    /// |R_i|² + Σ_j (S_j/S_i)|S_ij|² = 1 for every port of a lossless element (docs/physics.md §2).
    fn assert_energy_conserved(s: &Scatter, areas: &[f64], f: f64) {
        for i in 0..s.ports() {
            let mut energy = 0.0;
            for j in 0..s.ports() {
                energy += areas[j] / areas[i] * s.response(i, j, f, 343.0).norm_sqr();
            }
            assert!((energy - 1.0).abs() < 1e-12, "{s:?} port {i} at {f} Hz: {energy}");
        }
    }

    #[test]
    fn equal_area_tee_reflects_minus_one_third_and_transmits_two_thirds() {
        let a = area(0.15);
        let s = Scatter::Junction { areas_m2: vec![a, a, a], shunt_area_m2: 0.0, reflection_delay_s: vec![0.0; 3] };
        assert!((s.constant(0, 0) + 1.0 / 3.0).abs() < 1e-15);
        assert!((s.constant(0, 1) - 2.0 / 3.0).abs() < 1e-15);
        // Pressure continuity: 1 + S_ii = S_ji.
        assert!((1.0 + s.constant(1, 1) - s.constant(1, 0)).abs() < 1e-15);
    }

    fn t_joint(main_d: f64, side_d: f64, side: usize) -> (Scatter, Vec<f64>) {
        let mut areas = vec![area(main_d); 3];
        areas[side] = area(side_d);
        let (t_s, t_a) = t_joint_lengths(main_d / 2.0, side_d / 2.0);
        (Scatter::TJoint { areas_m2: areas.clone(), side, shunt_length_m: t_s, series_length_m: t_a }, areas)
    }

    /// The T-joint with masses: lossless (energy), reciprocal (S_ij/S_i = S_ji/S_j), the plane-wave
    /// junction as f → 0, and a reflection whose phase leaves −180° as the frequency grows (the
    /// shunt mass stiffens the side branch's entry).
    #[test]
    fn t_joint_is_lossless_reciprocal_and_plane_wave_at_low_frequency() {
        for (main_d, side_d, side) in [(0.15, 0.15, 2), (0.3, 0.1, 0), (0.2, 0.15, 1)] {
            let (s, areas) = t_joint(main_d, side_d, side);
            let plane = Scatter::Junction { areas_m2: areas.clone(), shunt_area_m2: 0.0, reflection_delay_s: vec![0.0; 3] };
            for f in [1.0, 300.0, 1000.0, 2500.0] {
                assert_energy_conserved(&s, &areas, f);
                for i in 0..3 {
                    for j in 0..3 {
                        let (sij, sji) = (s.response(i, j, f, 343.0), s.response(j, i, f, 343.0));
                        assert!((areas[j] * sij - areas[i] * sji).norm() < 1e-12 * areas[i], "{i}{j} at {f} Hz");
                    }
                }
            }
            for i in 0..3 {
                for j in 0..3 {
                    let (got, want) = (s.response(i, j, 1e-3, 343.0), plane.response(i, j, 1e-3, 343.0));
                    assert!((got - want).norm() < 1e-5, "{main_d} {side_d} {side}: S{i}{j} = {got} vs {want}");
                }
            }
            let mut matrix = vec![Complex64::new(0.0, 0.0); 9];
            s.responses(700.0, 0.0, 343.0, &mut matrix);
            assert!((matrix[side * 3 + side] - s.response(side, side, 700.0, 343.0)).norm() < 1e-15);
        }
        let (s, _) = t_joint(0.15, 0.15, 2);
        let r = s.response(0, 0, 1000.0, 343.0);
        assert!((r.norm() - 1.0 / 3.0).abs() < 0.02 && r.arg().abs() < 0.99 * std::f64::consts::PI, "{r}");
    }

    #[test]
    fn energy_is_conserved_at_every_lossless_element() {
        let (a, b, c) = (area(0.15), area(0.1), area(0.3));
        let elements = [
            (Scatter::Junction { areas_m2: vec![a, a, a], shunt_area_m2: 0.0, reflection_delay_s: vec![0.0; 3] }, vec![a, a, a]),
            (Scatter::Junction { areas_m2: vec![a, b, c, b], shunt_area_m2: 0.0, reflection_delay_s: vec![0.0; 4] }, vec![a, b, c, b]),
            (Scatter::Junction { areas_m2: vec![c, a], shunt_area_m2: 0.0, reflection_delay_s: vec![0.0; 2] }, vec![c, a]),
            (Scatter::Segment { area_ratio: 4.0, length_m: 0.2 }, vec![a, a]),
            (Scatter::Segment { area_ratio: 1.05, length_m: 0.02 }, vec![a, a]),
            (Scatter::Inertance { effective_length_m: 0.01 }, vec![a, a]),
        ];
        for (s, areas) in &elements {
            for f in [50.0, 400.0, 800.0, 1200.0, 3000.0] {
                assert_energy_conserved(s, areas, f);
            }
        }
    }

    #[test]
    fn manhole_reflects_strongly_and_tends_to_minus_one() {
        let a = area(0.15);
        let mh = Scatter::Junction { areas_m2: vec![a, a], shunt_area_m2: area(1.2), reflection_delay_s: vec![0.0; 2] };
        // docs/physics.md §2: 150 mm through a 1.2 m shaft: R = −0.970, T = 0.030.
        assert!((mh.constant(0, 0) + 0.970).abs() < 1e-3);
        assert!((mh.constant(0, 1) - 0.030).abs() < 1e-3);
        let huge = Scatter::Junction { areas_m2: vec![a, a], shunt_area_m2: area(100.0), reflection_delay_s: vec![0.0; 2] };
        assert!(huge.constant(0, 0) < -0.9999);
    }

    #[test]
    fn open_end_magnitude_falls_with_ka_and_matches_the_low_frequency_limit() {
        for ka in [0.01, 0.02, 0.05] {
            let lf = 1.0 - ka * ka / 2.0;
            assert!((unflanged_open_end_magnitude(ka) - lf).abs() < 0.05 * ka * ka, "ka={ka}");
        }
        let mut prev = 1.0;
        for n in 1..100 {
            let m = unflanged_open_end_magnitude(n as f64 * 0.03);
            assert!(m <= prev);
            prev = m;
        }
        // Values quoted for a 150 mm pipe at 500 / 1000 / 2000 Hz.
        let c = 343.0;
        for (f, expected) in [(500.0, 0.82), (1000.0, 0.54), (2000.0, 0.20)] {
            let ka = 2.0 * std::f64::consts::PI * f / c * 0.075;
            assert!((unflanged_open_end_magnitude(ka) - expected).abs() < 0.015, "{f} Hz");
        }
    }

    #[test]
    fn matrix_form_equals_the_entries() {
        let a = area(0.15);
        let elements = [
            Scatter::Segment { area_ratio: 3.0, length_m: 0.25 },
            Scatter::Inertance { effective_length_m: 0.2 },
            Scatter::Junction { areas_m2: vec![a, a, 0.5 * a], shunt_area_m2: 0.1, reflection_delay_s: vec![0.0; 3] },
            Scatter::OpenEnd { radius_m: 0.075, flanged: false },
        ];
        for s in &elements {
            let n = s.ports();
            let mut out = vec![Complex64::new(0.0, 0.0); n * n];
            s.responses(1234.0, 0.0, 343.0, &mut out);
            for e in 0..n * n {
                assert!((out[e] - s.response(e / n, e % n, 1234.0, 343.0)).norm() < 1e-14, "{s:?} entry {e}");
            }
        }
    }

    /// The face series sums to the segment's reflection, at real and at damped frequencies
    /// (where the solver evaluates it), so the renderer's face-by-face kernels and the exact
    /// solver's segment are one model.
    #[test]
    fn a_segments_face_echoes_sum_to_its_reflection() {
        let (m, l, c) = (5.0, 0.3, 343.0);
        let s = Scatter::Segment { area_ratio: m, length_m: l };
        let terms = segment_face_series(m, l, c, 1e-15, 1000);
        assert_eq!(terms[0], (-l / c, 2.0 / 3.0));
        let mut out = vec![Complex64::new(0.0, 0.0); 4];
        for (f, sigma) in [(400.0, 0.0), (1234.0, 0.0), (2900.0, 30.0), (700.0, 90.0)] {
            s.responses(f, sigma, c, &mut out);
            let sum: Complex64 = terms.iter().map(|&(t, a)| a * (-Complex64::new(sigma, 2.0 * std::f64::consts::PI * f) * t).exp()).sum();
            assert!((sum - out[0]).norm() < 1e-12, "{f} Hz, σ = {sigma}: series {sum}, segment {}", out[0]);
        }
    }

    #[test]
    fn blockage_tends_to_transparent_as_area_ratio_tends_to_one() {
        let s = Scatter::Segment { area_ratio: 1.0 + 1e-9, length_m: 0.3 };
        assert!(s.response(0, 0, 800.0, 343.0).norm() < 1e-8);
        assert!((s.response(0, 1, 800.0, 343.0).norm() - 1.0).abs() < 1e-8);
    }
}
