//! Enumeration of acoustic paths from the robot back to the robot.
//!
//! A pulse leaves the robot in both directions with unit amplitude (the normalisation of the
//! docs/physics.md §4, which makes the direct sound a unit pulse at t = 0). At every scatterer
//! the wave splits into a reflection (S_ii) and transmissions (S_ij). Every time a wave
//! reaches the robot it is recorded as an arrival and carries on (the robot is transparent).
//!
//! The search is depth first and stops a branch when
//! * a further reflection would exceed `max_order` (transmissions are free), or
//! * the path's amplitude at the reference frequency falls below `amplitude_floor`, or
//! * the path is longer than the impulse response (`max_length_m`).
//!
//! and gives up when it has explored more than `max_paths` branches (a `max_order` of 50 with
//! an `amplitude_floor` of 1e-300 would otherwise enumerate billions).
//!
//! The amplitude test prunes on the current amplitude; since a transmission into a narrower
//! pipe can raise the pressure amplitude (T up to 2), a pruned path could in principle grow
//! back above the floor. This is an approximation; the exact solver is the reference for it.

use super::attenuation::{Attenuation, LossLength};
use super::graph::{AcousticGraph, RobotSite};

/// Limits of the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchLimits {
    /// Most reflections on one path.
    pub max_order: u32,
    /// Smallest amplitude kept, relative to the direct sound.
    pub amplitude_floor: f64,
    /// Longest path length in m (c × impulse-response length).
    pub max_length_m: f64,
    /// Frequency at which amplitudes are evaluated, in Hz.
    pub reference_hz: f64,
    /// Most branches (complete or partial paths) the search may explore.
    pub max_paths: u64,
}

/// The search explored more than [`SearchLimits::max_paths`] branches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManyPaths;

/// One path from the robot back to the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Geometric length in m.
    pub length_m: f64,
    /// Extra delay from end corrections, in s.
    pub bulk_delay_s: f64,
    /// Product of the nominal scattering gains (no pipe loss).
    pub nominal_gain: f64,
    /// Product of the frequency-independent entries only.
    pub constant_gain: f64,
    /// Loss length Λ = (Σ m·L/a, Σ m·L/a²) (see `attenuation`).
    pub loss_length: LossLength,
    /// Number of reflections.
    pub order: u32,
    /// Times the wave passed the robot before this arrival.
    pub passes: u32,
    /// Whether the path entered a pipe that is not on the route.
    pub off_route: bool,
    /// Frequency-dependent entries (vertex, in port, out port) met on the way.
    pub factors: Vec<(u32, u8, u8)>,
    /// Vertices where the wave reflected or met a network node, in order.
    pub visited: Vec<u32>,
}

struct Walk<'a> {
    graph: &'a AcousticGraph,
    site: RobotSite,
    on_route: &'a [bool],
    limits: SearchLimits,
    nominal: &'a [Vec<f64>],
    /// The wall loss at the reference frequency, for pruning.
    attenuation: Attenuation,
    out: Vec<Path>,
    factors: Vec<(u32, u8, u8)>,
    visited: Vec<u32>,
    explored: u64,
}

#[derive(Clone, Copy)]
struct State {
    length_m: f64,
    bulk_delay_s: f64,
    nominal_gain: f64,
    constant_gain: f64,
    loss_length: LossLength,
    order: u32,
    passes: u32,
    off_route: bool,
}

/// All paths from the robot at `site` back to it, within `limits`, sorted by delay.
/// `on_route[s]` says whether segment `s` belongs to the route (to tell laterals apart).
pub fn enumerate(graph: &AcousticGraph, site: RobotSite, on_route: &[bool], limits: SearchLimits) -> Result<Vec<Path>, TooManyPaths> {
    enumerate_with(graph, &NominalGains::new(graph, limits.reference_hz), site, on_route, limits)
}

/// Every vertex's nominal gains ([`Scatter::nominal`](super::scattering::Scatter::nominal)) at
/// one reference frequency, computed once for all the robot positions of a survey.
#[derive(Debug, Clone)]
pub struct NominalGains(Vec<Vec<f64>>, Vec<usize>);

impl NominalGains {
    /// The gains of `graph`'s vertices at `reference_hz`.
    pub fn new(graph: &AcousticGraph, reference_hz: f64) -> Self {
        let c = graph.medium.speed_of_sound_mps;
        Self(
            graph
                .vertices
                .iter()
                .map(|v| {
                    let n = v.scatter.ports();
                    (0..n * n).map(|k| v.scatter.nominal(k / n, k % n, reference_hz, c)).collect()
                })
                .collect(),
            graph.vertices.iter().map(|v| v.scatter.ports()).collect(),
        )
    }

    /// The gain of vertex `v` from port `i` to port `j`.
    pub fn gain(&self, v: usize, i: usize, j: usize) -> f64 {
        self.0[v][i * self.1[v] + j]
    }
}

/// [`enumerate`] with the nominal gains at `limits.reference_hz` given.
pub fn enumerate_with(
    graph: &AcousticGraph,
    nominal: &NominalGains,
    site: RobotSite,
    on_route: &[bool],
    limits: SearchLimits,
) -> Result<Vec<Path>, TooManyPaths> {
    let c = graph.medium.speed_of_sound_mps;
    let mut walk = Walk {
        graph,
        site,
        on_route,
        limits,
        nominal: &nominal.0,
        attenuation: graph.wall_loss.at(limits.reference_hz),
        out: Vec::new(),
        factors: Vec::new(),
        visited: Vec::new(),
        explored: 0,
    };
    let seg = &graph.segments[site.segment];
    for end in 0..2 {
        let d = if end == 0 { site.from_end0_m } else { seg.length_m - site.from_end0_m };
        let st = State {
            length_m: d,
            bulk_delay_s: 0.0,
            nominal_gain: 1.0,
            constant_gain: 1.0,
            loss_length: seg.loss_per_m.times(d),
            order: 0,
            passes: 0,
            off_route: !on_route[site.segment],
        };
        walk.arrive(seg.ends[end], seg.port[end], st);
    }
    if walk.explored > limits.max_paths {
        return Err(TooManyPaths);
    }
    let mut out = walk.out;
    out.sort_by(|a, b| (a.length_m / c + a.bulk_delay_s).total_cmp(&(b.length_m / c + b.bulk_delay_s)));
    Ok(out)
}

impl Walk<'_> {
    fn arrive(&mut self, v: usize, in_port: usize, st: State) {
        let graph = self.graph;
        let c = graph.medium.speed_of_sound_mps;
        let vertex = &graph.vertices[v];
        let n = vertex.ports.len();
        for j in 0..n {
            let g = self.nominal[v][in_port * n + j];
            if g == 0.0 {
                continue;
            }
            let reflect = j == in_port;
            let order = st.order + reflect as u32;
            if order > self.limits.max_order {
                continue;
            }
            let (s, end) = vertex.ports[j];
            let seg = &graph.segments[s];
            let mut next = State {
                length_m: st.length_m + seg.length_m,
                bulk_delay_s: st.bulk_delay_s + vertex.scatter.bulk_delay_s(in_port, j, c),
                nominal_gain: st.nominal_gain * g,
                constant_gain: st.constant_gain,
                loss_length: st.loss_length + seg.loss_per_m.times(seg.length_m),
                order,
                passes: st.passes,
                off_route: st.off_route || !self.on_route[s],
            };
            // The wave reaches the robot (if it is on this segment) before the segment's end.
            let to_robot =
                (s == self.site.segment).then_some(if end == 0 { self.site.from_end0_m } else { seg.length_m - self.site.from_end0_m });
            let amplitude = |loss: LossLength| (next.nominal_gain * (-self.attenuation.np(loss)).exp()).abs();
            let arrival_loss = st.loss_length + seg.loss_per_m.times(to_robot.unwrap_or(0.0));
            if amplitude(arrival_loss) < self.limits.amplitude_floor {
                continue;
            }
            self.explored += 1;
            if self.explored > self.limits.max_paths {
                return;
            }
            let constant = vertex.scatter.is_constant();
            if constant {
                next.constant_gain *= vertex.scatter.constant(in_port, j);
            } else {
                self.factors.push((v as u32, in_port as u8, j as u8));
            }
            let mark = reflect || vertex.is_node;
            if mark {
                self.visited.push(v as u32);
            }
            if let Some(d) = to_robot {
                let length = st.length_m + d;
                if length <= self.limits.max_length_m {
                    self.out.push(Path {
                        length_m: length,
                        bulk_delay_s: next.bulk_delay_s,
                        nominal_gain: next.nominal_gain,
                        constant_gain: next.constant_gain,
                        loss_length: arrival_loss,
                        order: next.order,
                        passes: next.passes,
                        off_route: next.off_route,
                        factors: self.factors.clone(),
                        visited: self.visited.clone(),
                    });
                }
                next.passes += 1;
            }
            if next.length_m <= self.limits.max_length_m && amplitude(next.loss_length) >= self.limits.amplitude_floor {
                self.arrive(seg.ends[1 - end], seg.port[1 - end], next);
            }
            if mark {
                self.visited.pop();
            }
            if !constant {
                self.factors.pop();
            }
        }
    }
}
