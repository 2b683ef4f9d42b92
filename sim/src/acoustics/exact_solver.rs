//! The exact plane-wave solution of a pipe network in the frequency domain (docs/physics.md §4):
//! the reference against which the path synthesizer is checked, and the method of choice where
//! many paths overlap.
//!
//! **Unknowns.** Every segment e of the acoustic graph carries two travelling pressure waves:
//! a_e leaving its end 0 and b_e leaving its end 1, each referenced at the end it leaves. With
//! P_e = e^{−Γ_e L_e}, the wave arriving at end 1 is P_e·a_e and at end 0 it is P_e·b_e.
//!
//! **Equations.** At every scatterer, each outgoing wave is the scattering-matrix sum of the
//! incoming ones: out_j − Σ_i S_ij·P_i·(wave leaving the far end of port i's segment) = s_j.
//! The robot (and, for a transfer between two points, the receiver) is a *tap*: a transparent
//! two-port (S = [[0, 1], [1, 0]]) that splits its segment in two. The source tap injects
//! s = 1 on both ports, the normalisation QZ_c/2 = 1 (docs/physics.md §4) that makes the direct sound a unit
//! pulse; the pressure at a tap is then s + in₀ + in₁, and the *echo* part returned here is
//! in₀ + in₁ (the direct sound excluded, as in the path synthesizer).
//!
//! **Solve.** The system A(ω)x = s has 2 unknowns per segment and 2E + Σ deg² non-zeros, less
//! those of the one-port terminations (closed and open ends, dead-end manholes), which are
//! eliminated: a termination t at the far end of a piece returns R_t·P² of the wave sent
//! into it. Its
//! pattern does not change with frequency, so the symbolic sparse LU (faer, with a COLAMD
//! fill-reducing order) is computed once per robot position and only the numeric
//! factorisation is repeated per bin, into buffers allocated once.
//!
//! **Time aliasing.** The spectrum is evaluated at the complex frequency ω̃ = ω − jσ on a real
//! FFT grid of length N ≥ the impulse response, then h(t) = e^{σt}·irfft. With
//! σ = ln(1/ε)/T_fft, ε = [`ALIAS_EPSILON`], anything that would wrap around from beyond T_fft
//! comes back attenuated by ε. The damping is exact for every propagation delay (pipes and end
//! corrections), for the wall loss, whose β√s form is analytic (`attenuation`), and for the
//! blockages' and bends' responses, analytic in the wavenumber (`Scatter::responses`). Open
//! ends and reflection tables, given by magnitude, are evaluated at the real frequency. That is
//! an approximation: the response of such an element, of duration τ_e, is weighted by
//! e^{±στ_e} ≈ 1 ± στ_e, below 1 % for the sub-millisecond responses of open ends at
//! σ ≈ 30 s⁻¹. (Blockages at the real frequency made their faces' echoes, ±l/c from the
//! centre, 3 % weak and strong for 0.3 m.)
//!
//! **Band.** The spectrum is band-limited by a Gaussian roll-off, ½·erfc((f − f_c)/(√2σ_f)),
//! centred at 90 % of Nyquist with `TAPER_SIGMAS` standard deviations to 80 % of Nyquist
//! (where it is 1 to 10⁻⁹) and to Nyquist (0 to 10⁻⁹); below that the result is the full
//! plane-wave response, DC included (the damping makes H(σ) finite). The band limit is zero
//! phase, so every arrival rings before it; a Gaussian roll-off makes that ringing decay as a
//! Gaussian in time (a raised cosine's decays as 1/t³). That matters twice. Ringing from
//! before t = 0 wraps to the end of the period, where the e^{σt} undamping multiplies it by up
//! to 1/ε; the FFT period is [`GUARD_SHARE`] (and at least two leads) longer than the
//! response, so what wraps into an output sample has decayed below 10⁻¹⁰ first. And an echo
//! within a few samples of t = 0 rings into negative time: the last `lead` samples of the
//! period are kept as t < 0 (see [`ExactSolver::impulse_response`]) rather than dropped. No
//! low-edge taper is applied, for the same reason.
//!
//! **Off-axis sensor.** A sensor at radial position r = ρ·a excites and hears the first
//! circumferential mode (1,1) above its cut-on f₁₁ = 1.8412·c/(π d) (see [`sensor_mode`]).
//! That mode travels through the same network with the dispersive wavenumber
//! k_z = √(k² − k_c²); its echoes are solved by the same system with those propagation factors.

use super::attenuation::LossLength;
use super::graph::{AcousticGraph, RobotSite};
use super::paths::Path;
use super::sensor_mode::{self, MODE_11_ROOT};
use crate::error::SolverError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::lu::{LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMatRef, linalg::LuError};
use faer::{Conj, MatMut, Par};
use localize::dsp::deconvolution::fast_len;
use realfft::{ComplexToReal, RealFftPlanner};
use rustfft::num_complex::Complex64;
use std::f64::consts::PI;
use std::sync::Arc;

/// Wrap-around suppression ε: content beyond one FFT period comes back scaled by ε.
pub const ALIAS_EPSILON: f64 = 1e-4;
/// The FFT period exceeds the impulse response by this share of it (see "Band").
pub const GUARD_SHARE: f64 = 0.125;
/// The spectral taper is 1 (to 10⁻⁹) up to this share of Nyquist and 0 (to 10⁻⁹) at Nyquist.
const HIGH_EDGE_SHARE: f64 = 0.8;
/// Half the taper's transition band, from its centre to either edge, in standard deviations of
/// its Gaussian roll-off.
const TAPER_SIGMAS: f64 = 6.0;

/// Prepared solver for one acoustic graph, sample rate and impulse-response length.
pub struct ExactSolver {
    graph: AcousticGraph,
    sample_rate_hz: f64,
    n_samples: usize,
    /// Samples kept before t = 0 (see [`ExactSolver::impulse_response`]).
    lead: usize,
    fft_len: usize,
    damping_per_s: f64,
    plan: Arc<dyn ComplexToReal<f64>>,
    taper: Vec<f64>,
    /// Per vertex, its scattering entries (row-major, i·n + j) where they do not depend on
    /// frequency, and the bulk delay of each entry.
    fixed_entries: Vec<Option<Vec<Complex64>>>,
    bulk_delays_s: Vec<Vec<f64>>,
}

impl std::fmt::Debug for ExactSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExactSolver").field("fft_len", &self.fft_len).field("damping_per_s", &self.damping_per_s).finish()
    }
}

/// A stretch of pipe of the tapped graph.
#[derive(Debug, Clone, Copy)]
struct Piece {
    length_m: f64,
    loss_per_m: LossLength,
    radius_m: f64,
}

/// One contribution −S_ij·P_e to a non-zero of the system matrix.
#[derive(Debug, Clone, Copy)]
struct Coupling {
    slot: usize,
    vertex: usize,
    entry: usize,
    piece: usize,
    /// The one-port termination at the far end of `piece`, folded in as R_t·P² (see
    /// `System::new`).
    terminal: Option<usize>,
}

/// A wave arriving at the receiver: P·x[unknown], or R_t·P²·x[unknown] when the piece ends
/// at a termination t.
#[derive(Debug, Clone, Copy)]
struct Arriving {
    piece: usize,
    unknown: usize,
    terminal: Option<usize>,
}

/// The system for one set of taps: its sparsity pattern, symbolic LU and work buffers.
struct System {
    pieces: Vec<Piece>,
    /// Ports (piece, end) of each vertex; the first `graph.vertices.len()` are the graph's,
    /// then one two-port per tap.
    ports: Vec<Vec<(usize, usize)>>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    diagonal: Vec<usize>,
    couplings: Vec<Coupling>,
    symbolic: SymbolicLu<usize>,
    /// Unknowns (the outgoing waves) of the source tap.
    source: [usize; 2],
    /// The two waves arriving at the receiver tap.
    receiver: [Arriving; 2],
}

/// Which propagation the system is solved for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Propagation {
    /// The plane wave, k = ω̃/c.
    Plane,
    /// The (1,1) mode, k_z = √(k̃² − k_c²), k_c = 1.8412/a per piece.
    Mode11,
}

/// A complex frequency ω − jσ at which the system is solved.
#[derive(Debug, Clone, Copy, PartialEq)]
struct At {
    frequency_hz: f64,
    damping_per_s: f64,
}

impl At {
    /// s = σ + jω.
    fn laplace(self) -> Complex64 {
        Complex64::new(self.damping_per_s, 2.0 * PI * self.frequency_hz)
    }

    /// k̃ = ω̃/c = (ω − jσ)/c = −js/c.
    fn wavenumber(self, c: f64) -> Complex64 {
        Complex64::new(0.0, -1.0) * self.laplace() / c
    }
}

impl ExactSolver {
    /// Prepares the solver: impulse responses of `n_samples` samples at `sample_rate_hz` from
    /// t = 0, preceded by `lead` samples of negative time.
    pub fn new(graph: &AcousticGraph, sample_rate_hz: f64, n_samples: usize, lead: usize) -> Self {
        let guarded = ((n_samples as f64 * (1.0 + GUARD_SHARE)).ceil() as usize).max(n_samples + 2 * lead);
        let fft_len = fast_len(guarded.max(64));
        let t_fft = fft_len as f64 / sample_rate_hz;
        let bins = fft_len / 2 + 1;
        let nyquist = sample_rate_hz / 2.0;
        let taper = (0..bins)
            .map(|k| {
                let f = k as f64 * sample_rate_hz / fft_len as f64;
                let half_width = 0.5 * (1.0 - HIGH_EDGE_SHARE) * nyquist;
                let centre = nyquist - half_width;
                let sigma = half_width / TAPER_SIGMAS;
                if k == bins - 1 { 0.0 } else { 0.5 * libm::erfc((f - centre) / (std::f64::consts::SQRT_2 * sigma)) }
            })
            .collect();
        let c = graph.medium.speed_of_sound_mps;
        let fixed_entries = graph
            .vertices
            .iter()
            .map(|v| {
                let n = v.scatter.ports();
                v.scatter.is_constant().then(|| (0..n * n).map(|e| Complex64::new(v.scatter.constant(e / n, e % n), 0.0)).collect())
            })
            .collect();
        let bulk_delays_s = graph
            .vertices
            .iter()
            .map(|v| {
                let n = v.scatter.ports();
                (0..n * n).map(|e| v.scatter.bulk_delay_s(e / n, e % n, c)).collect()
            })
            .collect();
        Self {
            fixed_entries,
            bulk_delays_s,
            graph: graph.clone(),
            sample_rate_hz,
            n_samples,
            lead,
            fft_len,
            damping_per_s: (1.0 / ALIAS_EPSILON).ln() / t_fft,
            plan: RealFftPlanner::<f64>::new().plan_fft_inverse(fft_len),
            taper,
        }
    }

    /// FFT length N (a product of 2, 3 and 5 ≥ the impulse response).
    pub fn fft_len(&self) -> usize {
        self.fft_len
    }

    /// The damping σ in 1/s.
    pub fn damping_per_s(&self) -> f64 {
        self.damping_per_s
    }

    /// Frequency of bin k in Hz.
    pub fn frequency_hz(&self, k: usize) -> f64 {
        k as f64 * self.sample_rate_hz / self.fft_len as f64
    }

    /// The spectral taper on the bins.
    pub fn taper(&self) -> &[f64] {
        &self.taper
    }

    /// The echo transfer function from `source` to `receiver` on bins 0..=N/2, at the damped
    /// frequencies ω_k − jσ, taper not applied (the Nyquist bin is 0).
    pub fn spectrum(&self, source: RobotSite, receiver: RobotSite) -> Result<Vec<Complex64>, SolverError> {
        let sys = System::new(&self.graph, source, receiver)?;
        let mut out = vec![Complex64::new(0.0, 0.0); self.fft_len / 2 + 1];
        let mut work = Work::new(&sys);
        for (k, h) in out.iter_mut().enumerate().take(self.fft_len / 2) {
            *h = self.solve_at(&sys, &mut work, self.bin(k), Propagation::Plane)?;
        }
        Ok(out)
    }

    /// The echo transfer function H(f) (direct sound excluded, in units of it) of a robot at
    /// `site` at the real frequencies `frequencies_hz`: the undamped plane-wave solution, no
    /// taper, for comparison with other models at any frequency resolution.
    pub fn transfer_function(&self, site: RobotSite, frequencies_hz: &[f64]) -> Result<Vec<Complex64>, SolverError> {
        let sys = System::new(&self.graph, site, site)?;
        let mut work = Work::new(&sys);
        frequencies_hz
            .iter()
            .map(|&f| self.solve_at(&sys, &mut work, At { frequency_hz: f, damping_per_s: 0.0 }, Propagation::Plane))
            .collect()
    }

    /// The echo impulse response (direct sound excluded) of a robot at `site` whose sensor sits
    /// at `sensor_radius_ratio` = r/a of its pipe's radius (0 on the axis; see [`sensor_mode`]):
    /// `lead` samples of negative time (t = −lead/fs … −1/fs), then `n_samples` from t = 0. The
    /// band limit is zero phase, so an echo arriving within a few samples of t = 0 (a reflector
    /// beside the robot) rings before it; the lead keeps that pre-ringing instead of dropping it.
    pub fn impulse_response(&self, site: RobotSite, sensor_radius_ratio: f64) -> Result<Vec<f64>, SolverError> {
        self.impulse_response_of(site, sensor_radius_ratio, true)
    }

    /// The echo impulse response of the (1,1) mode alone, for a sensor at `sensor_radius_ratio`
    /// (all zeros on the axis). The path synthesizer adds it to its plane-wave response.
    pub fn mode_11_response(&self, site: RobotSite, sensor_radius_ratio: f64) -> Result<Vec<f64>, SolverError> {
        self.impulse_response_of(site, sensor_radius_ratio, false)
    }

    fn impulse_response_of(&self, site: RobotSite, ratio: f64, plane: bool) -> Result<Vec<f64>, SolverError> {
        let sys = System::new(&self.graph, site, site)?;
        let mut work = Work::new(&sys);
        let bins = self.fft_len / 2 + 1;
        let mut spectrum = vec![Complex64::new(0.0, 0.0); bins];
        let radius = self.graph.segments[site.segment].radius_m;
        let shape = sensor_mode::coupling(ratio);
        let cut_on_hz = sensor_mode::cut_on_hz(2.0 * radius, self.graph.medium.speed_of_sound_mps);
        for (k, h) in spectrum.iter_mut().enumerate().take(bins - 1) {
            if self.taper[k] == 0.0 {
                continue;
            }
            let mut v = Complex64::new(0.0, 0.0);
            if plane {
                v += self.solve_at(&sys, &mut work, self.bin(k), Propagation::Plane)?;
            }
            let f = self.frequency_hz(k);
            // Below f₁₁/2 the mode is evanescent (decaying by e^{−κL} with κ ≥ 0.87·k_c, 20 /m
            // in a 150 mm pipe) and neglected; starting there keeps the onset smooth.
            if shape > 0.0 && f > 0.5 * cut_on_hz {
                let k0 = self.bin(k).wavenumber(self.graph.medium.speed_of_sound_mps);
                let kz = sensor_mode::axial_wavenumber(k0, MODE_11_ROOT / radius);
                v += shape * sensor_mode::modal_gain(k0, kz) * self.solve_at(&sys, &mut work, self.bin(k), Propagation::Mode11)?;
            }
            *h = v * self.taper[k];
        }
        let mut samples = vec![0.0; self.fft_len];
        let mut scratch = self.plan.make_scratch_vec();
        // H(σ) is real for real scattering entries; a table's DC phase is dropped. With that
        // and the zero Nyquist bin, and the buffer lengths fixed above, the transform cannot
        // fail, so its result is not checked.
        spectrum[0].im = 0.0;
        let _ = self.plan.process_with_scratch(&mut spectrum, &mut samples, &mut scratch);
        // Sample i of the period is t = i/fs, except the last `lead` samples, which are the
        // negative times t = (i − N)/fs of the zero-phase band limit's pre-ringing; each is
        // undamped by e^{σt} at its own t.
        let n = self.fft_len;
        let at = |i: usize, t: f64| samples[i] * (self.damping_per_s * t).exp() / n as f64;
        let fs = self.sample_rate_hz;
        let before = (n - self.lead..n).map(|i| at(i, (i as f64 - n as f64) / fs));
        Ok(before.chain((0..self.n_samples).map(|i| at(i, i as f64 / fs))).collect())
    }

    /// The path sum Σ_p A_p(ω̃)·e^{−s τ_p} on the solver's bins (s = σ + jω), with the same
    /// element responses and losses: the path synthesizer's answer before rendering, to
    /// compare with [`ExactSolver::spectrum`].
    pub fn path_spectrum(&self, paths: &[Path]) -> Vec<Complex64> {
        let c = self.graph.medium.speed_of_sound_mps;
        let bins = self.fft_len / 2 + 1;
        let mut out = vec![Complex64::new(0.0, 0.0); bins];
        let mut entries = Vec::new();
        for (k, h) in out.iter_mut().enumerate().take(bins - 1) {
            let f = self.frequency_hz(k);
            let s = self.bin(k).laplace();
            let root_s = s.sqrt();
            for p in paths {
                let tau = p.length_m / c + p.bulk_delay_s;
                let mut v = (-s * tau - self.graph.wall_loss.exponent(p.loss_length, root_s)).exp() * p.constant_gain;
                for &(vx, i, j) in &p.factors {
                    let scatter = &self.graph.vertices[vx as usize].scatter;
                    let n = scatter.ports();
                    entries.resize(n * n, Complex64::new(0.0, 0.0));
                    scatter.responses(f, self.damping_per_s, c, &mut entries);
                    v *= entries[i as usize * n + j as usize];
                }
                *h += v;
            }
        }
        out
    }

    /// The damped frequency of bin k.
    fn bin(&self, k: usize) -> At {
        At { frequency_hz: self.frequency_hz(k), damping_per_s: self.damping_per_s }
    }

    /// Every vertex's scattering entries at `at`, bulk delays included.
    fn fill_entries(&self, work: &mut Work, at: At) {
        let c = self.graph.medium.speed_of_sound_mps;
        let s = at.laplace();
        for (v, vertex) in self.graph.vertices.iter().enumerate() {
            let n = vertex.scatter.ports();
            let out = &mut work.entries[v];
            match &self.fixed_entries[v] {
                Some(fixed) => out[..n * n].copy_from_slice(fixed),
                None => vertex.scatter.responses(at.frequency_hz, at.damping_per_s, c, out),
            }
            for (x, &delay) in out.iter_mut().zip(&self.bulk_delays_s[v]) {
                if delay != 0.0 {
                    *x *= (-s * delay).exp();
                }
            }
        }
        work.entries_at = Some(at);
    }

    /// Solves the system at `at` and returns in₀ + in₁ at the receiver.
    fn solve_at(&self, sys: &System, work: &mut Work, at: At, prop: Propagation) -> Result<Complex64, SolverError> {
        let f = at.frequency_hz;
        let k0 = at.wavenumber(self.graph.medium.speed_of_sound_mps);
        if work.entries_at != Some(at) {
            self.fill_entries(work, at);
        }
        let root_s = at.laplace().sqrt();
        for (p, piece) in work.propagation.iter_mut().zip(&sys.pieces) {
            let (kz, grazing) = match prop {
                Propagation::Plane => (k0, 1.0),
                Propagation::Mode11 => {
                    let kz = sensor_mode::axial_wavenumber(k0, MODE_11_ROOT / piece.radius_m);
                    (kz, sensor_mode::modal_gain(k0, kz).norm())
                }
            };
            let loss = self.graph.wall_loss.exponent(piece.loss_per_m.times(piece.length_m * grazing), root_s);
            *p = (Complex64::new(0.0, -1.0) * kz * piece.length_m - loss).exp();
        }
        work.values.iter_mut().for_each(|x| *x = Complex64::new(0.0, 0.0));
        for &d in &sys.diagonal {
            work.values[d] += 1.0;
        }
        for cp in &sys.couplings {
            let mut e = if cp.vertex < self.graph.vertices.len() { work.entries[cp.vertex][cp.entry] } else { Complex64::new(1.0, 0.0) };
            e *= work.propagation[cp.piece];
            if let Some(t) = cp.terminal {
                e *= work.entries[t][0] * work.propagation[cp.piece];
            }
            work.values[cp.slot] -= e;
        }
        let n = sys.col_ptr.len() - 1;
        let singular = |_: LuError| SolverError::Singular { frequency_hz: f };
        let pattern = SymbolicSparseColMatRef::new_checked(n, n, &sys.col_ptr, None, &sys.row_idx);
        let a = SparseColMatRef::new(pattern, &work.values);
        let stack = MemStack::new(&mut work.buffer);
        let lu = sys.symbolic.factorize_numeric_lu(&mut work.numeric, a, Par::Seq, stack, Default::default()).map_err(singular)?;
        work.rhs.iter_mut().for_each(|x| *x = Complex64::new(0.0, 0.0));
        work.rhs[sys.source[0]] = Complex64::new(1.0, 0.0);
        work.rhs[sys.source[1]] = Complex64::new(1.0, 0.0);
        let rhs = MatMut::from_column_major_slice_mut(&mut work.rhs, n, 1);
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
        let h = sys
            .receiver
            .iter()
            .map(|a| {
                let p = work.propagation[a.piece];
                let wave = p * work.rhs[a.unknown];
                a.terminal.map_or(wave, |t| wave * work.entries[t][0] * p)
            })
            .sum::<Complex64>();
        if h.is_finite() { Ok(h) } else { Err(SolverError::Singular { frequency_hz: f }) }
    }
}

/// Per-solve buffers.
struct Work {
    propagation: Vec<Complex64>,
    entries: Vec<Vec<Complex64>>,
    /// The frequency `entries` hold.
    entries_at: Option<At>,
    values: Vec<Complex64>,
    rhs: Vec<Complex64>,
    numeric: NumericLu<usize, Complex64>,
    buffer: MemBuffer,
}

impl Work {
    fn new(sys: &System) -> Self {
        let n = sys.col_ptr.len() - 1;
        let factor = sys.symbolic.factorize_numeric_lu_scratch::<Complex64>(Par::Seq, Default::default());
        let solve = sys.symbolic.solve_in_place_scratch::<Complex64>(1, Par::Seq);
        Work {
            propagation: vec![Complex64::new(0.0, 0.0); sys.pieces.len()],
            entries: sys.ports.iter().map(|p| vec![Complex64::new(0.0, 0.0); p.len() * p.len()]).collect(),
            entries_at: None,
            values: vec![Complex64::new(0.0, 0.0); sys.row_idx.len()],
            rhs: vec![Complex64::new(0.0, 0.0); n],
            numeric: NumericLu::new(),
            buffer: MemBuffer::new(factor.or(solve)),
        }
    }
}

impl System {
    /// The tapped graph for a source and a receiver (one tap when they coincide), its sparsity
    /// pattern and symbolic factorisation.
    fn new(graph: &AcousticGraph, source: RobotSite, receiver: RobotSite) -> Result<Self, SolverError> {
        let mut taps = vec![source];
        if receiver != source {
            taps.push(receiver);
        }
        let n_vertices = graph.vertices.len();
        let mut ports: Vec<Vec<(usize, usize)>> = graph.vertices.iter().map(|v| vec![(usize::MAX, 0); v.ports.len()]).collect();
        let mut pieces = Vec::new();
        // Tap vertex index and its two ports' pieces.
        let mut tap_ports: Vec<[usize; 2]> = vec![[0, 0]; taps.len()];
        for (s, seg) in graph.segments.iter().enumerate() {
            let mut cuts: Vec<(f64, usize)> =
                taps.iter().enumerate().filter(|(_, t)| t.segment == s).map(|(i, t)| (t.from_end0_m, i)).collect();
            cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut at = 0.0;
            let mut prev: (usize, usize) = (seg.ends[0], seg.port[0]);
            let mut stations: Vec<((usize, usize), f64)> = Vec::new();
            for &(x, tap) in &cuts {
                stations.push((prev, x - at));
                prev = (n_vertices + tap, 0);
                at = x;
            }
            stations.push((prev, seg.length_m - at));
            for (k, &(start, len)) in stations.iter().enumerate() {
                let piece = pieces.len();
                pieces.push(Piece { length_m: len, loss_per_m: seg.loss_per_m, radius_m: seg.radius_m });
                // End 0 of this piece.
                if start.0 < n_vertices {
                    ports[start.0][start.1] = (piece, 0);
                } else {
                    tap_ports[start.0 - n_vertices][1] = piece;
                }
                // End 1: the next cut's tap, or the segment's end vertex.
                if k + 1 < stations.len() {
                    tap_ports[cuts[k].1][0] = piece;
                } else {
                    ports[seg.ends[1]][seg.port[1]] = (piece, 1);
                }
            }
        }
        for tp in &tap_ports {
            ports.push(vec![(tp[0], 1), (tp[1], 0)]);
        }
        // A one-port termination t at the far end of piece e, seen from vertex v's port i,
        // returns R_t·P_e² times v's own outgoing wave on that port: its wave is eliminated
        // and the system keeps one unknown per port of every other vertex (the tapped piece
        // always has the tap at one end, so no piece has two terminations that matter).
        let mut end_vertex = vec![[usize::MAX; 2]; pieces.len()];
        for (v, vp) in ports.iter().enumerate() {
            for &(piece, end) in vp {
                end_vertex[piece][end] = v;
            }
        }
        let is_terminal = |v: usize| v < n_vertices && ports[v].len() == 1;
        let mut index = vec![[usize::MAX; 2]; pieces.len()];
        let mut n = 0;
        for (v, vp) in ports.iter().enumerate() {
            if !is_terminal(v) {
                for &(piece, end) in vp {
                    index[piece][end] = n;
                    n += 1;
                }
            }
        }
        let terminal_at = |piece: usize, end: usize| Some(end_vertex[piece][end]).filter(|&t| is_terminal(t));
        // Matrix entries: the diagonal, and for vertex v, out port j, in port i: row of
        // (out j), column of the wave leaving the far end of in-port i's piece (or of v's own
        // wave on port i when that far end is a termination).
        let mut entries: Vec<(usize, usize, Option<Coupling>)> = Vec::new();
        for (v, vp) in ports.iter().enumerate() {
            if is_terminal(v) {
                continue;
            }
            let deg = vp.len();
            let is_tap = v >= n_vertices;
            for (j, &(pj, ej)) in vp.iter().enumerate() {
                let row = index[pj][ej];
                entries.push((row, row, None));
                for (i, &(pi, ei)) in vp.iter().enumerate() {
                    if is_tap && i == j {
                        continue;
                    }
                    let terminal = terminal_at(pi, 1 - ei);
                    let col = if terminal.is_some() { index[pi][ei] } else { index[pi][1 - ei] };
                    entries.push((row, col, Some(Coupling { slot: 0, vertex: v, entry: i * deg + j, piece: pi, terminal })));
                }
            }
        }
        entries.sort_by_key(|e| (e.1, e.0));
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::new();
        let mut diagonal = Vec::new();
        let mut couplings = Vec::new();
        let mut last: Option<(usize, usize)> = None;
        for (row, col, coupling) in entries {
            if last != Some((row, col)) {
                row_idx.push(row);
                col_ptr[col + 1] = row_idx.len();
                last = Some((row, col));
            }
            let slot = row_idx.len() - 1;
            match coupling {
                None => diagonal.push(slot),
                Some(c) => couplings.push(Coupling { slot, ..c }),
            }
        }
        for c in 1..=n {
            col_ptr[c] = col_ptr[c].max(col_ptr[c - 1]);
        }
        let pattern = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_lu(pattern, LuSymbolicParams::default()).map_err(|e| SolverError::Symbolic(format!("{e:?}")))?;
        let src = &ports[n_vertices];
        let rcv = &ports[n_vertices + taps.len() - 1];
        let arriving = |(piece, end): (usize, usize)| match terminal_at(piece, 1 - end) {
            Some(t) => Arriving { piece, unknown: index[piece][end], terminal: Some(t) },
            None => Arriving { piece, unknown: index[piece][1 - end], terminal: None },
        };
        Ok(System {
            source: [index[src[0].0][src[0].1], index[src[1].0][src[1].1]],
            receiver: [arriving(rcv[0]), arriving(rcv[1])],
            pieces,
            ports,
            col_ptr,
            row_idx,
            diagonal,
            couplings,
            symbolic,
        })
    }
}
