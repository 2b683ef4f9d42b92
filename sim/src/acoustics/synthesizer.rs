//! The impulse response a robot's co-located loudspeaker and microphone measure at a point
//! of a route: paths enumerated and labelled, and the response rendered from them or solved
//! exactly (`SynthesisMethod`). An off-axis sensor adds the (1,1) mode, which only the exact
//! solver can propagate (its dispersion spreads an echo over far longer than a path kernel).

use super::exact_solver::ExactSolver;
use super::graph::{AcousticGraph, RobotSite};
use super::impulse_response::{DEFAULT_KERNEL_LEN, Renderer, face_terms};
use super::paths::{NominalGains, Path, SearchLimits, enumerate_with};
use super::settings::{CheckedSynthesis, SynthesisMethod, SynthesisSettings};
use crate::error::Result;
use crate::network::{Network, Route};
use localize::dataset::truth::{Arrival, ArrivalKind};

/// A rendered impulse response with its labelled arrivals.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpulseResponse {
    /// Position along the route in m.
    pub position_m: f64,
    /// The echo response at the synthesizer's sample rate, from t = −[`LEAD_SAMPLES`]/fs:
    /// `samples[LEAD_SAMPLES]` is t = 0. The direct sound (a unit pulse at t = 0) is not
    /// included: a survey adds it as the speaker-to-microphone coupling. The samples before
    /// t = 0 hold the pre-ringing of the band-limited echoes that arrive within a few samples
    /// of the emission (a reflector beside the robot); a recording convolves them too.
    pub samples: Vec<f64>,
    /// Arrivals sorted by delay.
    pub arrivals: Vec<Arrival>,
}

/// Samples of negative time kept before every impulse response: the renderer's half kernel,
/// which also holds the exact solver's pre-ringing to below 10⁻⁵ of an echo at t = 0.
pub const LEAD_SAMPLES: usize = DEFAULT_KERNEL_LEN / 2;

impl ImpulseResponse {
    /// The response from t = 0 on.
    pub fn causal(&self) -> &[f64] {
        &self.samples[LEAD_SAMPLES..]
    }

    /// The response over one period [0, T) with the pre-ringing of negative time folded
    /// circularly into its last samples (the DFT convention), plus `direct` times the direct
    /// sound at t = 0: the form written to `ir.wav`. Its DFT is the transfer function of the
    /// network at the DFT's frequencies (to the part of the response that outlasts T).
    pub fn folded(&self, direct: f64) -> Vec<f64> {
        let mut out = self.causal().to_vec();
        let n = out.len() as i64;
        if n == 0 {
            return out;
        }
        for (k, v) in self.samples[..LEAD_SAMPLES].iter().enumerate() {
            out[(k as i64 - LEAD_SAMPLES as i64).rem_euclid(n) as usize] += v;
        }
        out[0] += direct;
        out
    }
}

/// Samples of an impulse response of `settings.duration_s` at its sample rate.
fn samples_of(settings: &SynthesisSettings) -> usize {
    (settings.duration_s * settings.sample_rate_hz as f64).round() as usize
}

/// Synthesizes impulse responses along one route of one network.
#[derive(Debug)]
pub struct Synthesizer<'a> {
    net: &'a Network,
    route: Route,
    graph: AcousticGraph,
    renderer: Renderer,
    exact: Option<ExactSolver>,
    on_route: Vec<bool>,
    nominal: NominalGains,
    limits: SearchLimits,
    settings: CheckedSynthesis,
}

impl<'a> Synthesizer<'a> {
    /// Prepares synthesis along `route` with `settings`.
    pub fn new(net: &'a Network, route: Route, settings: CheckedSynthesis) -> Self {
        let graph = AcousticGraph::new(net, settings.junction, &route);
        let renderer = Renderer::new(&graph, settings.sample_rate_hz as f64, DEFAULT_KERNEL_LEN, settings.amplitude_floor);
        let on_route = graph.segments.iter().map(|s| route.contains(s.pipe)).collect();
        let limits = SearchLimits {
            max_order: settings.max_order,
            amplitude_floor: settings.amplitude_floor,
            max_length_m: settings.duration_s * net.medium.speed_of_sound_mps,
            reference_hz: settings.reference_frequency_hz,
            max_paths: net.limits.max_paths,
        };
        let exact = (settings.method == SynthesisMethod::Exact || settings.sensor_radius_ratio > 0.0)
            .then(|| ExactSolver::new(&graph, settings.sample_rate_hz as f64, samples_of(&settings), LEAD_SAMPLES));
        let nominal = NominalGains::new(&graph, limits.reference_hz);
        Self { net, route, graph, renderer, exact, on_route, nominal, limits, settings }
    }

    /// The acoustic graph.
    pub fn graph(&self) -> &AcousticGraph {
        &self.graph
    }

    /// Where the robot is in the acoustic graph at route position `x_m`.
    pub fn site(&self, x_m: f64) -> Result<RobotSite> {
        self.graph.robot_site(self.net, &self.route, x_m)
    }

    /// The route.
    pub fn route(&self) -> &Route {
        &self.route
    }

    /// The settings in use.
    pub fn settings(&self) -> &SynthesisSettings {
        &self.settings
    }

    /// Number of samples of a rendered impulse response.
    pub fn n_samples(&self) -> usize {
        samples_of(&self.settings)
    }

    /// The paths at route position `x_m`.
    pub fn paths(&self, x_m: f64) -> Result<Vec<Path>> {
        self.enumerate(self.site(x_m)?, x_m)
    }

    fn enumerate(&self, site: RobotSite, x_m: f64) -> Result<Vec<Path>> {
        enumerate_with(&self.graph, &self.nominal, site, &self.on_route, self.limits).map_err(|_| {
            crate::limits::exceeded(
                &self.net.source,
                "synthesis",
                "amplitude_floor",
                format!(
                    "at x = {x_m} m the path search (max_order = {}, amplitude_floor = {:e}) explores more paths",
                    self.limits.max_order, self.limits.amplitude_floor
                ),
                format!("{} paths", self.limits.max_paths),
                "raise amplitude_floor or lower max_order, or raise [limits] max_paths",
            )
            .into()
        })
    }

    /// Labels paths as arrivals: one per echo of the faces of every blockage or joint the path
    /// reflects at (see [`face_terms`]; the renderer draws faces within a sample of each other
    /// as one kernel), and paths that arrive together through
    /// the same reflectors folded into one (see `fold`).
    pub fn arrivals(&self, paths: &[Path]) -> Vec<Arrival> {
        let c = self.net.medium.speed_of_sound_mps;
        let attenuation = self.graph.wall_loss.at(self.settings.reference_frequency_hz);
        let mut echoes = Vec::with_capacity(paths.len());
        for (n, p) in paths.iter().enumerate() {
            let (split, terms) = face_terms(&self.graph, p, self.limits.amplitude_floor, 0.0);
            // The path's gain without its split reflections, whose faces' terms replace them.
            let unsplit: f64 = p
                .factors
                .iter()
                .enumerate()
                .filter(|(n, _)| !split.contains(n))
                .map(|(_, &(v, i, j))| self.nominal.gain(v as usize, i as usize, j as usize))
                .product();
            let amplitude = p.constant_gain * unsplit * (-attenuation.np(p.loss_length)).exp();
            let delay_s = self.renderer.delay_s(p);
            echoes.extend(terms.into_iter().map(|(shift_s, factor)| Echo {
                delay_s: delay_s + shift_s,
                amplitude: amplitude * factor,
                path: n,
            }));
        }
        let reflectors: Vec<Vec<u32>> = paths
            .iter()
            .map(|p| {
                let mut ids = p.visited.clone();
                ids.sort_unstable();
                ids
            })
            .collect();
        fold(echoes, paths, &reflectors)
            .into_iter()
            .map(|(e, multiplicity)| {
                let p = &paths[e.path];
                Arrival {
                    delay_s: e.delay_s,
                    distance_m: c * e.delay_s / 2.0,
                    amplitude: e.amplitude,
                    order: p.order,
                    kind: match p.order {
                        1 if p.off_route => ArrivalKind::LateralEnd,
                        1 => ArrivalKind::FirstOrder,
                        _ if p.off_route && p.passes == 0 => ArrivalKind::LateralDetour,
                        2 => ArrivalKind::SecondOrder,
                        _ => ArrivalKind::HigherOrder,
                    },
                    path: p.visited.iter().map(|&v| self.graph.vertices[v as usize].label.clone()).collect(),
                    is_static: p.order == 2 && p.passes == 1,
                    multiplicity,
                }
            })
            .collect()
    }

    /// The echo transfer function H(f) at route position `x_m` and the real frequencies
    /// `frequencies_hz`, from the exact plane-wave solve (whatever the method), in units of the
    /// direct sound: the total pressure response is 1 + H.
    pub fn transfer_function(&self, x_m: f64, frequencies_hz: &[f64]) -> Result<Vec<rustfft::num_complex::Complex64>> {
        let site = self.site(x_m)?;
        let fs = self.settings.sample_rate_hz as f64;
        let solve = |e: &ExactSolver| e.transfer_function(site, frequencies_hz);
        Ok(match &self.exact {
            Some(e) => solve(e)?,
            None => solve(&ExactSolver::new(&self.graph, fs, 64, 0))?,
        })
    }

    /// The impulse response at route position `x_m`.
    pub fn impulse_response(&self, x_m: f64) -> Result<ImpulseResponse> {
        let site = self.site(x_m)?;
        let paths = self.enumerate(site, x_m)?;
        let ratio = self.settings.sensor_radius_ratio;
        let samples = match (&self.exact, self.settings.method) {
            (Some(exact), SynthesisMethod::Exact) => exact.impulse_response(site, ratio)?,
            (Some(exact), SynthesisMethod::Paths) => {
                let mut h = self.renderer.render(&self.graph, &paths, self.n_samples(), LEAD_SAMPLES);
                for (v, m) in h.iter_mut().zip(exact.mode_11_response(site, ratio)?) {
                    *v += m;
                }
                h
            }
            (None, _) => self.renderer.render(&self.graph, &paths, self.n_samples(), LEAD_SAMPLES),
        };
        Ok(ImpulseResponse { position_m: x_m, samples, arrivals: self.arrivals(&paths) })
    }
}

/// One echo of one path, before folding.
#[derive(Debug, Clone, Copy)]
struct Echo {
    delay_s: f64,
    amplitude: f64,
    /// Index of its path.
    path: usize,
}

/// Folds echoes of the same delay (within 1 ns), order and reflectors (`reflectors[path]`:
/// the sorted vertex ids of `paths[path].visited`) into one, their amplitudes summed, with how many were folded: the two
/// directions round a static echo, and the mirror images of any path, reach the microphone
/// together and add in the samples. Sorted by delay; of echoes folded together, the first
/// path's is kept.
fn fold(mut echoes: Vec<Echo>, paths: &[Path], reflectors: &[Vec<u32>]) -> Vec<(Echo, u32)> {
    echoes.sort_by(|x, y| x.delay_s.total_cmp(&y.delay_s));
    let mut out: Vec<(Echo, u32)> = Vec::with_capacity(echoes.len());
    let order = |e: &Echo| paths[e.path].order;
    for x in echoes {
        // Candidates of equal delay sit at the end of `out` (sorted), a few at most.
        let same = out
            .iter()
            .rev()
            .take_while(|(o, _)| x.delay_s - o.delay_s < 1e-9)
            .position(|(o, _)| order(o) == order(&x) && reflectors[o.path] == reflectors[x.path]);
        match same {
            Some(back) => {
                let i = out.len() - 1 - back;
                out[i].0.amplitude += x.amplitude;
                out[i].1 += 1;
            }
            None => out.push((x, 1)),
        }
    }
    out
}
