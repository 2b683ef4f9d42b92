//! The acoustic graph: every scatterer of a network as a vertex, every stretch of pipe between
//! two scatterers as a segment.
//!
//! A network node is one vertex; each feature along a pipe is another, which splits the pipe
//! into segments. The robot is not a vertex: it sits inside one segment and is transparent to
//! waves (its body is not modelled), so paths pass it freely (docs/physics.md §4).

use super::attenuation::{LossLength, WallLoss};
use super::scattering::{BEND_EFFECTIVE_LENGTH_PER_DIAMETER, FLANGED_END_CORRECTION, Scatter, main_ports, t_joint_lengths};
use super::settings::JunctionModel;
use crate::error::Result;
use crate::network::layout::{FeatureKind, NodeKind};
use crate::network::medium::Medium;
use crate::network::{Network, Route};
use petgraph::graph::EdgeIndex;
use std::f64::consts::PI;

/// A scatterer.
#[derive(Debug, Clone)]
pub struct Vertex {
    /// Id of the node or feature.
    pub label: std::sync::Arc<str>,
    /// True for network nodes, false for features along a pipe.
    pub is_node: bool,
    /// The physical model.
    pub scatter: Scatter,
    /// (segment, which end of it) for each port.
    pub ports: Vec<(usize, usize)>,
}

/// A stretch of uniform pipe between two vertices.
#[derive(Debug, Clone)]
pub struct Segment {
    /// Vertex at each end; end 0 is nearer the pipe's `from` node.
    pub ends: [usize; 2],
    /// Port index of this segment on each end vertex.
    pub port: [usize; 2],
    /// Length in m.
    pub length_m: f64,
    /// Loss length per metre: the segment adds `length_m` times this to a path's loss length.
    pub loss_per_m: LossLength,
    /// Internal radius of the pipe in m.
    pub radius_m: f64,
    /// The pipe it belongs to.
    pub pipe: EdgeIndex,
    /// Distance of end 0 from the pipe's `from` node, in m.
    pub start_offset_m: f64,
}

/// Where the robot is: inside `segment`, `from_end0_m` from its end 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSite {
    /// The segment.
    pub segment: usize,
    /// Distance from the segment's end 0 in m.
    pub from_end0_m: f64,
}

/// The acoustic graph of a network.
#[derive(Debug, Clone)]
pub struct AcousticGraph {
    /// The air.
    pub medium: Medium,
    /// Its wall-loss model.
    pub wall_loss: WallLoss,
    /// Scatterers.
    pub vertices: Vec<Vertex>,
    /// Pipe stretches.
    pub segments: Vec<Segment>,
    pipe_segments: Vec<Vec<usize>>,
}

fn area(d: f64) -> f64 {
    PI * d * d / 4.0
}

/// The side branch among the three ports of junction `node` (port pipes `pipes`, areas
/// `areas`): the narrowest pipe if one is at least 1 % narrower than the others; else, when the
/// junction and the far nodes of its pipes have plan positions, the pipe left out of the most
/// nearly opposite pair (the main); else, when `route` passes the junction, the pipe it does
/// not take; else the last-listed pipe.
fn side_branch(net: &Network, route: &Route, node: petgraph::graph::NodeIndex, pipes: &[EdgeIndex], areas: &[f64]) -> usize {
    let narrowest = (0..3).min_by(|&i, &j| areas[i].total_cmp(&areas[j])).unwrap_or(2);
    if (0..3).all(|i| i == narrowest || areas[narrowest] < 0.99 * areas[i]) {
        return narrowest;
    }
    let g = &net.graph;
    let direction = |e: EdgeIndex| -> Option<[f64; 2]> {
        let pipe = &g[e];
        let far = if pipe.from == node { pipe.to } else { pipe.from };
        let (p0, p1) = (g[node].position?, g[far].position?);
        let (dx, dy) = (p1[0] - p0[0], p1[1] - p0[1]);
        let norm = dx.hypot(dy);
        (norm > 0.0).then(|| [dx / norm, dy / norm])
    };
    let dirs: Option<Vec<[f64; 2]>> = pipes.iter().map(|&e| direction(e)).collect();
    match dirs {
        Some(d) => {
            let dot = |i: usize, j: usize| d[i][0] * d[j][0] + d[i][1] * d[j][1];
            // The side is the port left out of the most nearly opposite pair.
            let pair = |side: usize| {
                let [a, b] = main_ports(side);
                dot(a, b)
            };
            (0..3).min_by(|&s, &t| pair(s).total_cmp(&pair(t))).unwrap_or(2)
        }
        None => {
            let off: Vec<usize> = (0..3).filter(|&i| !route.contains(pipes[i])).collect();
            if off.len() == 1 { off[0] } else { 2 }
        }
    }
}

impl AcousticGraph {
    /// Builds the graph of a network, with its plain junctions modelled by `junction`; `route`
    /// tells a T-joint's side branch from its main where the layout's geometry does not.
    pub fn new(net: &Network, junction: JunctionModel, route: &Route) -> Self {
        let c = net.medium.speed_of_sound_mps;
        let g = &net.graph;
        let mut vertices: Vec<Vertex> = g
            .node_indices()
            .map(|n| Vertex { label: g[n].id.as_str().into(), is_node: true, scatter: Scatter::ClosedEnd, ports: Vec::new() })
            .collect();
        let mut segments: Vec<Segment> = Vec::new();
        let mut pipe_segments = vec![Vec::new(); g.edge_count()];
        // Port areas of each vertex, in port order.
        let mut port_area: Vec<Vec<f64>> = vec![Vec::new(); vertices.len()];
        // The pipe of each port of each network node.
        let mut port_pipe: Vec<Vec<EdgeIndex>> = vec![Vec::new(); vertices.len()];
        for e in g.edge_indices() {
            let pipe = &g[e];
            let a = area(pipe.diameter_m);
            let mut chain = vec![(pipe.from.index(), 0.0)];
            for f in &pipe.features {
                let scatter = match (&f.reflection, f.kind) {
                    (Some(r), _) => Scatter::Override { reflection: r.clone(), areas_m2: vec![a, a] },
                    (None, FeatureKind::Joint | FeatureKind::Blockage) => {
                        Scatter::Segment { area_ratio: 1.0 / f.open_area_ratio, length_m: f.length_m }
                    }
                    (None, FeatureKind::Bend) => {
                        Scatter::Inertance { effective_length_m: BEND_EFFECTIVE_LENGTH_PER_DIAMETER * pipe.diameter_m }
                    }
                };
                vertices.push(Vertex { label: f.id.as_str().into(), is_node: false, scatter, ports: Vec::new() });
                port_area.push(Vec::new());
                chain.push((vertices.len() - 1, f.at_m));
            }
            chain.push((pipe.to.index(), pipe.length_m));
            for w in chain.windows(2) {
                let (v0, x0) = w[0];
                let (v1, x1) = w[1];
                let s = segments.len();
                let p0 = vertices[v0].ports.len();
                vertices[v0].ports.push((s, 0));
                port_area[v0].push(a);
                if let Some(pp) = port_pipe.get_mut(v0) {
                    pp.push(e);
                }
                let p1 = vertices[v1].ports.len();
                vertices[v1].ports.push((s, 1));
                port_area[v1].push(a);
                if let Some(pp) = port_pipe.get_mut(v1) {
                    pp.push(e);
                }
                segments.push(Segment {
                    ends: [v0, v1],
                    port: [p0, p1],
                    length_m: x1 - x0,
                    loss_per_m: LossLength::per_metre(pipe.diameter_m / 2.0, pipe.loss_multiplier),
                    radius_m: pipe.diameter_m / 2.0,
                    pipe: e,
                    start_offset_m: x0,
                });
                pipe_segments[e.index()].push(s);
            }
        }
        for n in g.node_indices() {
            let node = &g[n];
            let areas = port_area[n.index()].clone();
            vertices[n.index()].scatter = match (&node.reflection, node.kind) {
                (Some(r), _) => Scatter::Override { reflection: r.clone(), areas_m2: areas },
                (None, NodeKind::ClosedEnd) => Scatter::ClosedEnd,
                (None, NodeKind::OpenEnd) => Scatter::OpenEnd { radius_m: (areas[0] / PI).sqrt(), flanged: node.flanged },
                (None, NodeKind::Junction) if junction == JunctionModel::TJoint && areas.len() == 3 => {
                    let side = side_branch(net, route, n, &port_pipe[n.index()], &areas);
                    let main = areas.iter().enumerate().filter(|&(i, _)| i != side).map(|(_, a)| *a).fold(0.0, f64::max);
                    let (t_s, t_a) = t_joint_lengths((main / PI).sqrt(), (areas[side] / PI).sqrt());
                    Scatter::TJoint { areas_m2: areas, side, shunt_length_m: t_s, series_length_m: t_a }
                }
                (None, NodeKind::Junction) => {
                    Scatter::Junction { reflection_delay_s: vec![0.0; areas.len()], areas_m2: areas, shunt_area_m2: 0.0 }
                }
                (None, NodeKind::Manhole) => Scatter::Junction {
                    reflection_delay_s: areas.iter().map(|a| 2.0 * FLANGED_END_CORRECTION * (a / PI).sqrt() / c).collect(),
                    areas_m2: areas,
                    shunt_area_m2: area(node.diameter_m),
                },
                (None, NodeKind::Bend) => {
                    Scatter::Inertance { effective_length_m: BEND_EFFECTIVE_LENGTH_PER_DIAMETER * 2.0 * (areas[0] / PI).sqrt() }
                }
            };
        }
        Self { medium: net.medium, wall_loss: WallLoss::new(&net.medium), vertices, segments, pipe_segments }
    }

    /// Where route position `x_m` lies. A robot exactly on a scatterer is moved 1 mm into the
    /// segment, so that it lies strictly between two scatterers as the path model assumes.
    pub fn robot_site(&self, net: &Network, route: &Route, x_m: f64) -> Result<RobotSite> {
        let (pipe, offset) = route.locate(net, x_m)?;
        let segs = &self.pipe_segments[pipe.index()];
        let s = segs
            .iter()
            .copied()
            .find(|&s| offset <= self.segments[s].start_offset_m + self.segments[s].length_m)
            .unwrap_or(segs[segs.len() - 1]);
        let seg = &self.segments[s];
        let nudge = 1e-3_f64.min(seg.length_m / 2.0);
        let d = (offset - seg.start_offset_m).clamp(nudge, seg.length_m - nudge);
        Ok(RobotSite { segment: s, from_end0_m: d })
    }
}
