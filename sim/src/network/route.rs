//! Routes: the sequence of pipes a robot drives, and the map of features along it.
//!
//! Positions along a route are metres from its start, as in the paper's maps (Section III-A).

use super::Network;
use super::layout::{FeatureKind, NodeKind, RouteSpec};
use crate::error::{ConfigError, Result, SimError};
use petgraph::graph::{EdgeIndex, NodeIndex};
use petgraph::visit::EdgeRef;
use serde::Serialize;

/// One pipe of a route, driven forwards (from → to) or backwards.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    /// The pipe.
    pub pipe: EdgeIndex,
    /// True when driven from the pipe's `from` node to its `to` node.
    pub forward: bool,
    /// Route position of the leg's start in m.
    pub start_m: f64,
    /// Leg length in m.
    pub length_m: f64,
}

/// A connected sequence of pipes.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// The legs in driving order.
    pub legs: Vec<Leg>,
    /// The nodes at the legs' ends (one more than legs).
    pub nodes: Vec<NodeIndex>,
    /// Total length in m.
    pub length_m: f64,
}

/// A reflective feature of the route's map (paper eq. 3): a position and a lateral length.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapFeature {
    /// Id of the node or feature.
    pub id: String,
    /// Position along the route in m.
    pub position_m: f64,
    /// Length of the lateral pipe in m (0 for manholes, route ends and blockages).
    pub lateral_length_m: f64,
}

/// The map M = {M_c, M_l} of a route.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RouteMap {
    /// Route length in m.
    pub route_length_m: f64,
    /// Features sorted by position.
    pub features: Vec<MapFeature>,
    /// Positions of the route's minor reflectors, sorted, m: joints and bends. They echo
    /// weakly, so a map may show them but need not; they are not features.
    pub minor_m: Vec<f64>,
}

impl RouteMap {
    /// The map without its ids, as the measurement model and the truth file hold it.
    pub fn pipe_map(&self) -> localize::measurement_model::PipeMap {
        localize::measurement_model::PipeMap::new(self.positions_m(), self.lateral_lengths_m())
    }

    /// M_c: feature positions in m.
    pub fn positions_m(&self) -> Vec<f64> {
        self.features.iter().map(|f| f.position_m).collect()
    }
    /// M_l: lateral lengths in m.
    pub fn lateral_lengths_m(&self) -> Vec<f64> {
        self.features.iter().map(|f| f.lateral_length_m).collect()
    }
}

impl Route {
    /// Builds a route from a `[route]` table (or the CLI's `FROM..TO`); `context` names it in errors.
    pub fn from_spec(net: &Network, spec: &RouteSpec, context: &str) -> Result<Self> {
        let (file, table) = context
            .split_once(": [")
            .map(|(f, t)| (f.to_string(), t.trim_end_matches(']').to_string()))
            .unwrap_or((net.source.clone(), "route".into()));
        let err = |field: &str, m: String| -> SimError { ConfigError::new(&file, table.clone(), field, m).into() };
        match (&spec.from, &spec.to, &spec.pipes) {
            (Some(from), Some(to), None) => {
                let a = net.node(from).ok_or_else(|| err("from", format!("unknown node `{from}`; the nodes are: {}", net.node_ids())))?;
                let b = net.node(to).ok_or_else(|| err("to", format!("unknown node `{to}`; the nodes are: {}", net.node_ids())))?;
                if a == b {
                    return Err(err("to", "a route needs two different end nodes".into()));
                }
                Self::shortest(net, a, b)
                    .ok_or_else(|| err("to", format!("the route is not connected: no pipes lead from `{from}` to `{to}`")))
            }
            (None, None, Some(pipes)) => {
                if pipes.is_empty() {
                    return Err(err("pipes", "must name at least one pipe".into()));
                }
                let mut edges = Vec::new();
                for p in pipes {
                    edges.push(net.pipe(p).ok_or_else(|| err("pipes", format!("unknown pipe `{p}`")))?);
                }
                Self::from_pipes(net, &edges).map_err(|m| err("pipes", m))
            }
            _ => Err(err("from", "give either `from` and `to`, or `pipes`".into())),
        }
    }

    /// The shortest route between two nodes, by length.
    pub fn shortest(net: &Network, a: NodeIndex, b: NodeIndex) -> Option<Self> {
        let (_, nodes) = petgraph::algo::astar(&net.graph, a, |n| n == b, |e| e.weight().length_m, |_| 0.0)?;
        let edges: Vec<EdgeIndex> = nodes
            .windows(2)
            .map(|w| {
                net.graph.edges_connecting(w[0], w[1]).min_by(|x, y| x.weight().length_m.total_cmp(&y.weight().length_m)).map(|e| e.id())
            })
            .collect::<Option<_>>()?;
        Self::build(net, a, &edges).ok()
    }

    /// A route through the given pipes in order.
    pub fn from_pipes(net: &Network, edges: &[EdgeIndex]) -> std::result::Result<Self, String> {
        let first = &net.graph[edges[0]];
        let start = if edges.len() == 1 {
            first.from
        } else {
            let second = &net.graph[edges[1]];
            if first.to == second.from || first.to == second.to { first.from } else { first.to }
        };
        Self::build(net, start, edges)
    }

    fn build(net: &Network, start: NodeIndex, edges: &[EdgeIndex]) -> std::result::Result<Self, String> {
        let mut nodes = vec![start];
        let mut legs = Vec::new();
        let mut pos = 0.0;
        for &e in edges {
            let pipe = &net.graph[e];
            let here = *nodes.last().unwrap_or(&start);
            let (forward, next) = if pipe.from == here {
                (true, pipe.to)
            } else if pipe.to == here {
                (false, pipe.from)
            } else {
                return Err(format!("the route is not connected: pipe `{}` does not touch node `{}`", pipe.id, net.graph[here].id));
            };
            if nodes.contains(&next) {
                return Err(format!("the route visits node `{}` twice", net.graph[next].id));
            }
            legs.push(Leg { pipe: e, forward, start_m: pos, length_m: pipe.length_m });
            pos += pipe.length_m;
            nodes.push(next);
        }
        Ok(Self { legs, nodes, length_m: pos })
    }

    /// The longest of the shortest routes between two manholes (or, with fewer than two
    /// manholes, between any two nodes that end pipes). This is the default route.
    pub fn longest_between_manholes(net: &Network) -> Result<Self> {
        let pick =
            |pred: &dyn Fn(NodeKind) -> bool| -> Vec<NodeIndex> { net.graph.node_indices().filter(|&n| pred(net.graph[n].kind)).collect() };
        let mut ends = pick(&|k| k == NodeKind::Manhole);
        if ends.len() < 2 {
            ends = pick(&|k| matches!(k, NodeKind::Manhole | NodeKind::ClosedEnd | NodeKind::OpenEnd));
        }
        // One Dijkstra per end gives its distance to every other end: O(E·(V log V)) per
        // end instead of one A* search per pair (a 1000-manhole chain took 81 s). The first
        // pair in (i, j) order that is longer than every earlier one by over 1e-9 m wins.
        let mut best: Option<(f64, NodeIndex, NodeIndex)> = None;
        for (i, &a) in ends.iter().enumerate() {
            let dist = petgraph::algo::dijkstra(&net.graph, a, None, |e| e.weight().length_m);
            for &b in &ends[i + 1..] {
                if let Some(&d) = dist.get(&b)
                    && best.is_none_or(|(x, _, _)| d > x + 1e-9)
                {
                    best = Some((d, a, b));
                }
            }
        }
        best.and_then(|(_, a, b)| Self::shortest(net, a, b)).ok_or_else(|| {
            SimError::from(ConfigError::new(
                &net.source,
                "route",
                "from",
                "no route given and no two manholes or pipe ends are connected; add a [route] table",
            ))
        })
    }

    /// Where route position `x_m` is: (pipe, distance from the pipe's `from` node).
    pub fn locate(&self, net: &Network, x_m: f64) -> Result<(EdgeIndex, f64)> {
        if !(x_m.is_finite() && (0.0..=self.length_m).contains(&x_m)) {
            return Err(SimError::Request(format!("position {x_m} m is off the route, which runs from 0 to {} m", self.length_m)));
        }
        let leg = self.legs.iter().find(|l| x_m <= l.start_m + l.length_m).unwrap_or(&self.legs[self.legs.len() - 1]);
        let along = x_m - leg.start_m;
        let offset = if leg.forward { along } else { net.graph[leg.pipe].length_m - along };
        Ok((leg.pipe, offset))
    }

    /// Route position of a point `offset_m` along `pipe` (from its `from` node), if on the route.
    pub fn position_of(&self, net: &Network, pipe: EdgeIndex, offset_m: f64) -> Option<f64> {
        let leg = self.legs.iter().find(|l| l.pipe == pipe)?;
        Some(leg.start_m + if leg.forward { offset_m } else { net.graph[pipe].length_m - offset_m })
    }

    /// Whether `pipe` is part of the route.
    pub fn contains(&self, pipe: EdgeIndex) -> bool {
        self.legs.iter().any(|l| l.pipe == pipe)
    }

    /// `FROM..TO` by node ids.
    pub fn label(&self, net: &Network) -> String {
        format!("{}..{}", net.graph[self.nodes[0]].id, net.graph[self.nodes[self.nodes.len() - 1]].id)
    }

    /// The map along the route: the end nodes and manholes on the route (lateral length 0), each
    /// pipe that branches off at a junction on the route (at the junction, with the branch
    /// pipe's length as lateral length: the far end is the branch's next node), and blockages.
    /// Pipes beyond a manhole are hidden by it (it reflects about 97 %) and are not mapped.
    /// Joints and bends are weak reflectors and are left out of the features, as the paper's
    /// maps leave them out; they are listed apart (`minor_m`), so that a map that shows one is
    /// not charged with a phantom.
    pub fn map(&self, net: &Network) -> RouteMap {
        let mut features = Vec::new();
        let mut minor_m = Vec::new();
        for (k, &n) in self.nodes.iter().enumerate() {
            let node = &net.graph[n];
            let pos = if k == 0 { 0.0 } else { self.legs[k - 1].start_m + self.legs[k - 1].length_m };
            let branches: Vec<_> = net.graph.edges(n).filter(|e| !self.contains(e.id())).collect();
            let is_end = k == 0 || k == self.nodes.len() - 1;
            if !is_end && branches.is_empty() && node.kind == NodeKind::Bend {
                minor_m.push(pos);
            } else if is_end || node.kind == NodeKind::Manhole || branches.is_empty() {
                features.push(MapFeature { id: node.id.clone(), position_m: pos, lateral_length_m: 0.0 });
            } else {
                for e in branches {
                    features.push(MapFeature {
                        id: format!("{}>{}", node.id, e.weight().id),
                        position_m: pos,
                        lateral_length_m: e.weight().length_m,
                    });
                }
            }
        }
        for leg in &self.legs {
            for f in &net.graph[leg.pipe].features {
                let Some(p) = self.position_of(net, leg.pipe, f.at_m) else { continue };
                match f.kind {
                    FeatureKind::Blockage => features.push(MapFeature { id: f.id.clone(), position_m: p, lateral_length_m: 0.0 }),
                    FeatureKind::Joint | FeatureKind::Bend => minor_m.push(p),
                }
            }
        }
        features.sort_by(|a, b| a.position_m.total_cmp(&b.position_m).then(a.lateral_length_m.total_cmp(&b.lateral_length_m)));
        minor_m.sort_by(f64::total_cmp);
        RouteMap { route_length_m: self.length_m, features, minor_m }
    }
}
