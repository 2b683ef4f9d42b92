//! The impulse response a robot's co-located loudspeaker and microphone measure at a point
//! of a route: paths enumerated and labelled, and the response rendered from them or solved
//! exactly (`SynthesisMethod`). An off-axis sensor adds the (1,1) mode, which only the exact
//! solver can propagate (its dispersion spreads an echo over far longer than a path kernel).

use super::exact_solver::ExactSolver;
use super::graph::{AcousticGraph, RobotSite};
use super::impulse_response::{DEFAULT_KERNEL_LEN, Renderer};
use super::paths::{Path, SearchLimits, enumerate};
use crate::error::Result;
use crate::network::{Network, Route, SynthesisMethod, SynthesisSettings};
use localize::dataset::truth::{Arrival, ArrivalKind};

/// A rendered impulse response with its labelled arrivals.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpulseResponse {
    /// Position along the route in m.
    pub position_m: f64,
    /// Samples at the synthesizer's sample rate. The direct sound (a unit pulse at t = 0) is
    /// not included: a survey adds it as the speaker-to-microphone coupling.
    pub samples: Vec<f64>,
    /// Arrivals sorted by delay.
    pub arrivals: Vec<Arrival>,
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
    limits: SearchLimits,
    settings: SynthesisSettings,
}

impl<'a> Synthesizer<'a> {
    /// Prepares synthesis along `route` with `settings`.
    pub fn new(net: &'a Network, route: Route, settings: SynthesisSettings) -> Self {
        let graph = AcousticGraph::new(net);
        let renderer = Renderer::new(&graph, settings.sample_rate_hz as f64, DEFAULT_KERNEL_LEN);
        let on_route = graph.segments.iter().map(|s| route.contains(s.pipe)).collect();
        let limits = SearchLimits {
            max_order: settings.max_order,
            amplitude_floor: settings.amplitude_floor,
            max_length_m: settings.duration_s * net.speed_of_sound_mps,
            reference_hz: settings.reference_frequency_hz,
            max_paths: net.limits.max_paths,
        };
        let exact = (settings.method == SynthesisMethod::Exact || settings.sensor_radius_ratio > 0.0)
            .then(|| ExactSolver::new(&graph, settings.sample_rate_hz as f64, samples_of(&settings)));
        Self { net, route, graph, renderer, exact, on_route, limits, settings }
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
        enumerate(&self.graph, site, &self.on_route, self.limits).map_err(|_| {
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

    /// Labels paths as arrivals.
    pub fn arrivals(&self, paths: &[Path]) -> Vec<Arrival> {
        let c = self.net.speed_of_sound_mps;
        let k = super::attenuation::loss_per_unit_length(self.settings.reference_frequency_hz, c);
        paths
            .iter()
            .map(|p| {
                let delay_s = self.renderer.delay_s(p);
                let kind = match p.order {
                    1 if p.off_route => ArrivalKind::LateralEnd,
                    1 => ArrivalKind::FirstOrder,
                    2 => ArrivalKind::SecondOrder,
                    _ => ArrivalKind::HigherOrder,
                };
                Arrival {
                    delay_s,
                    distance_m: c * delay_s / 2.0,
                    amplitude: p.nominal_gain * (-p.loss_length * k).exp(),
                    order: p.order,
                    kind,
                    path: p.visited.iter().map(|&v| self.graph.vertices[v as usize].label.clone()).collect(),
                    is_static: p.order == 2 && p.passes == 1,
                }
            })
            .collect()
    }

    /// The impulse response at route position `x_m`.
    pub fn impulse_response(&self, x_m: f64) -> Result<ImpulseResponse> {
        let site = self.site(x_m)?;
        let paths = self.enumerate(site, x_m)?;
        let ratio = self.settings.sensor_radius_ratio;
        let samples = match (&self.exact, self.settings.method) {
            (Some(exact), SynthesisMethod::Exact) => exact.impulse_response(site, ratio)?,
            (Some(exact), SynthesisMethod::Paths) => {
                let mut h = self.renderer.render(&paths, self.n_samples());
                for (v, m) in h.iter_mut().zip(exact.mode_11_response(site, ratio)?) {
                    *v += m;
                }
                h
            }
            (None, _) => self.renderer.render(&paths, self.n_samples()),
        };
        Ok(ImpulseResponse { position_m: x_m, samples, arrivals: self.arrivals(&paths) })
    }
}
