//! Pipe networks: the validated model of a layout, as a petgraph graph.
//!
//! Nodes of the graph are manholes, junctions, pipe ends and corners; edges are pipes, each
//! carrying its features (joints, blockages, bends) sorted along it. A layout is parsed into
//! [`layout::Layout`] and checked once by [`Network::from_layout`]; after that every field is
//! known to be valid.

pub mod generate;
pub mod layout;
pub mod medium;
pub mod reflection;
pub mod route;
pub mod shipped;

use crate::error::{ConfigError, Result, SimError};
use layout::{FeatureKind, Layout, NodeKind, ReflectionSpec};
use medium::{DEFAULT_RELATIVE_HUMIDITY, DEFAULT_SPEED_OF_SOUND_MPS, DEFAULT_TEMPERATURE_C, Medium};
use petgraph::graph::{EdgeIndex, NodeIndex, UnGraph};
use reflection::{Reflection, ReflectionTable};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use route::{MapFeature, Route, RouteMap};

/// Default internal pipe diameter in m (150 mm, the paper's lab pipe).
pub const DEFAULT_PIPE_DIAMETER_M: f64 = 0.15;
/// Widest pipe or manhole a layout may give, m: the largest sewer tunnels are about 15 m
/// across. A wider value is a unit error, and would overflow the wall-loss and end-correction
/// formulas into arrivals without a delay.
pub const MAX_PIPE_DIAMETER_M: f64 = 20.0;
/// Plausible ranges: a value outside is accepted (it may be meant) but warned about, as the
/// likely sign of a wrong unit. Pipes wider than 3 m are tunnels; pipes shorter than 1 cm are
/// a millimetre value; air in a pipe between −40 °C and 230 °C lies within 250–450 m/s.
pub const PLAUSIBLE_DIAMETER_M: f64 = 3.0;
/// See [`PLAUSIBLE_DIAMETER_M`].
pub const PLAUSIBLE_LENGTH_M: f64 = 0.01;
/// See [`PLAUSIBLE_DIAMETER_M`].
pub const PLAUSIBLE_SPEED_OF_SOUND_MPS: (f64, f64) = (250.0, 450.0);
/// Default manhole shaft diameter in m.
pub const DEFAULT_MANHOLE_DIAMETER_M: f64 = 1.2;
/// Default open-area ratio of a joint: a lip that narrows the bore by 5 % of its area.
pub const DEFAULT_JOINT_OPEN_AREA: f64 = 0.95;
/// Default axial length of a joint's lip in m.
pub const DEFAULT_JOINT_LENGTH_M: f64 = 0.02;
/// Default open-area ratio of a blockage.
pub const DEFAULT_BLOCKAGE_OPEN_AREA: f64 = 0.5;
/// Default axial length of a blockage in m.
pub const DEFAULT_BLOCKAGE_LENGTH_M: f64 = 0.1;

/// A network node.
#[derive(Debug, Clone)]
pub struct Node {
    /// Unique id.
    pub id: String,
    /// Kind.
    pub kind: NodeKind,
    /// Plan coordinates in m, if given.
    pub position: Option<[f64; 2]>,
    /// Shaft diameter in m (manholes).
    pub diameter_m: f64,
    /// Open ends: flanged or not.
    pub flanged: bool,
    /// Junction shape label ("T" or "Y").
    pub shape: Option<String>,
    /// User override of the reflection coefficient.
    pub reflection: Option<Reflection>,
}

/// A feature along a pipe.
#[derive(Debug, Clone)]
pub struct Feature {
    /// Unique id.
    pub id: String,
    /// Kind.
    pub kind: FeatureKind,
    /// Position of the feature's centre, in m from the pipe's `from` node.
    pub at_m: f64,
    /// Open area share (joints and blockages).
    pub open_area_ratio: f64,
    /// Axial length in m (joints and blockages).
    pub length_m: f64,
    /// User override.
    pub reflection: Option<Reflection>,
}

/// A pipe (graph edge).
#[derive(Debug, Clone)]
pub struct Pipe {
    /// Unique id.
    pub id: String,
    /// Start node (positions along the pipe count from here).
    pub from: NodeIndex,
    /// End node.
    pub to: NodeIndex,
    /// Length in m.
    pub length_m: f64,
    /// Internal diameter in m.
    pub diameter_m: f64,
    /// Attenuation multiplier (≥ 0).
    pub loss_multiplier: f64,
    /// Features sorted by position.
    pub features: Vec<Feature>,
}

impl Pipe {
    /// Cross-section area in m².
    pub fn area_m2(&self) -> f64 {
        std::f64::consts::PI * self.diameter_m * self.diameter_m / 4.0
    }
}

/// A validated pipe network.
#[derive(Debug, Clone)]
pub struct Network {
    /// Name from the layout.
    pub name: String,
    /// Description from the layout.
    pub description: String,
    /// The file it was read from (`<string>` when parsed from text).
    pub source: String,
    /// The air in the pipes.
    pub medium: Medium,
    /// The graph.
    pub graph: UnGraph<Node, Pipe>,
    /// Limits on the work the layout may ask for.
    pub limits: crate::limits::Limits,
    /// Values accepted but outside their plausible range (a likely unit error), each naming
    /// the file, the table and the field; the command line prints them.
    pub warnings: Vec<String>,
    route_spec: Option<layout::RouteSpec>,
    nodes_by_id: HashMap<String, NodeIndex>,
    pipes_by_id: HashMap<String, EdgeIndex>,
}

impl Network {
    /// Validates a parsed layout's topology, geometry and air (its `[synthesis]` and
    /// `[survey]` tables belong to [`crate::scenario::Scenario`]).
    pub fn from_layout(layout: Layout, source: &str, base_dir: &Path) -> Result<Self> {
        let err = |table: String, field: &str, msg: String| SimError::from(ConfigError::new(source, table, field, msg));
        let medium = check_medium(&layout.medium, source)?;
        let speed = medium.speed_of_sound_mps;
        let mut warnings = Vec::new();
        let (c_lo, c_hi) = PLAUSIBLE_SPEED_OF_SOUND_MPS;
        if !(c_lo..=c_hi).contains(&speed) {
            let field = if layout.medium.speed_of_sound_mps.is_some() { "speed_of_sound_mps" } else { "temperature_c" };
            warnings.push(format!(
                "{source}: [medium] {field}: a speed of sound of {speed:.1} m/s is outside {c_lo}–{c_hi} m/s (air in a pipe); is the unit right?"
            ));
        }
        let limits = layout.limits.unwrap_or_default();
        limits.check(source)?;
        let mut graph = UnGraph::<Node, Pipe>::new_undirected();
        let mut nodes_by_id = HashMap::new();
        let mut ids_seen: HashMap<String, String> = HashMap::new();
        let mut claim = |id: &str, table: String| -> Result<()> {
            if id.trim().is_empty() {
                return Err(err(table, "id", "must not be empty".into()));
            }
            if let Some(first) = ids_seen.insert(id.to_string(), table.clone()) {
                return Err(err(table, "id", format!("duplicate id `{id}` (already used in [{first}])")));
            }
            Ok(())
        };
        for n in &layout.nodes {
            let table = format!("nodes.\"{}\"", n.id);
            claim(&n.id, table.clone())?;
            if let Some(p) = n.position
                && !p.iter().all(|v| v.is_finite())
            {
                return Err(err(table, "position", "must be two finite numbers [x_m, y_m]".into()));
            }
            let diameter_m = match (n.kind, n.diameter_m) {
                (NodeKind::Manhole, None) => DEFAULT_MANHOLE_DIAMETER_M,
                (NodeKind::Manhole, Some(d)) => {
                    let d = positive(d, &table, "diameter_m", source)?;
                    if d > MAX_PIPE_DIAMETER_M {
                        return Err(err(
                            table,
                            "diameter_m",
                            format!("{d:.3e} m is wider than any manhole ({MAX_PIPE_DIAMETER_M} m); is the unit metres?"),
                        ));
                    }
                    d
                }
                (_, Some(_)) => {
                    return Err(err(table, "diameter_m", "only manholes take a diameter (a pipe's diameter belongs to the pipe)".into()));
                }
                (_, None) => 0.0,
            };
            if n.flanged.is_some() && n.kind != NodeKind::OpenEnd {
                return Err(err(table, "flanged", "only open ends can be flanged".into()));
            }
            if let Some(s) = &n.shape
                && (n.kind != NodeKind::Junction || !(s == "T" || s == "Y"))
            {
                return Err(err(table, "shape", format!("a junction's shape is \"T\" or \"Y\", got \"{s}\" on a {:?}", n.kind)));
            }
            let reflection = n.reflection.as_ref().map(|r| reflection(r, &table, source, base_dir)).transpose()?;
            let idx = graph.add_node(Node {
                id: n.id.clone(),
                kind: n.kind,
                position: n.position,
                diameter_m,
                flanged: n.flanged.unwrap_or(false),
                shape: n.shape.clone(),
                reflection,
            });
            nodes_by_id.insert(n.id.clone(), idx);
        }
        let mut pipes_by_id = HashMap::new();
        for p in &layout.pipes {
            let table = format!("pipes.\"{}\"", p.id);
            claim(&p.id, table.clone())?;
            let node = |field: &str, id: &str| {
                nodes_by_id.get(id).copied().ok_or_else(|| {
                    err(table.clone(), field, format!("unknown node `{id}`; the [[nodes]] ids are: {}", sorted_keys(&nodes_by_id)))
                })
            };
            let (from, to) = (node("from", &p.from)?, node("to", &p.to)?);
            if from == to {
                return Err(err(table, "to", format!("a pipe must join two different nodes, both ends are `{}`", p.from)));
            }
            let length_m = positive(p.length_m, &table, "length_m", source)?;
            if length_m < PLAUSIBLE_LENGTH_M {
                warnings.push(format!(
                    "{source}: [{table}] length_m: a pipe of {length_m} m is shorter than {PLAUSIBLE_LENGTH_M} m; is the unit metres?"
                ));
            }
            if length_m > limits.max_pipe_length_m {
                return Err(crate::limits::exceeded(
                    source,
                    &table,
                    "length_m",
                    format!("a pipe of {length_m:.3e} m"),
                    format!("{} m", limits.max_pipe_length_m),
                    "is the unit metres? A longer pipe needs [limits] max_pipe_length_m",
                )
                .into());
            }
            let diameter_m = positive(p.diameter_m.unwrap_or(DEFAULT_PIPE_DIAMETER_M), &table, "diameter_m", source)?;
            if diameter_m > MAX_PIPE_DIAMETER_M {
                return Err(err(
                    table,
                    "diameter_m",
                    format!(
                        "{diameter_m:.3e} m is wider than any pipe ({MAX_PIPE_DIAMETER_M} m, the largest tunnels); is the unit metres?"
                    ),
                ));
            }
            if diameter_m > PLAUSIBLE_DIAMETER_M {
                warnings.push(format!(
                    "{source}: [{table}] diameter_m: {diameter_m} m is wider than {PLAUSIBLE_DIAMETER_M} m (a tunnel); is the unit metres?"
                ));
            }
            let loss_multiplier = p.loss_multiplier.unwrap_or(1.0);
            if !(loss_multiplier.is_finite() && loss_multiplier >= 0.0) {
                return Err(err(table, "loss_multiplier", format!("must be a number ≥ 0, got {loss_multiplier}")));
            }
            let mut features = Vec::new();
            for (n, f) in p.features.iter().enumerate() {
                let ftable = format!("{table}.features[{n}]");
                let id = f.id.clone().unwrap_or_else(|| format!("{}.{}{}", p.id, kind_name(f.kind), n + 1));
                claim(&id, ftable.clone())?;
                features.push(feature(
                    f.kind,
                    id,
                    f.at_m,
                    f.open_area_ratio,
                    f.length_m,
                    f.reflection.as_ref(),
                    length_m,
                    &ftable,
                    source,
                    base_dir,
                )?);
            }
            if let Some(s) = p.joint_spacing_m {
                let s = positive(s, &table, "joint_spacing_m", source)?;
                let joints = (length_m / s).ceil() - 1.0;
                if joints > limits.max_joints_per_pipe as f64 {
                    return Err(crate::limits::exceeded(
                        source,
                        &table,
                        "joint_spacing_m",
                        format!("joints every {s} m along {length_m} m make {joints:.0} joints"),
                        limits.max_joints_per_pipe,
                        "use a wider spacing, or raise [limits] max_joints_per_pipe",
                    )
                    .into());
                }
                if s <= DEFAULT_JOINT_LENGTH_M {
                    return Err(err(
                        table,
                        "joint_spacing_m",
                        format!(
                            "joints every {s} m would overlap: each joint is {DEFAULT_JOINT_LENGTH_M} m long; give a spacing above that"
                        ),
                    ));
                }
                let mut k = 1;
                while (k as f64) * s < length_m - 1e-9 {
                    let id = format!("{}.joint@{:.2}", p.id, k as f64 * s);
                    claim(&id, table.clone())?;
                    // The last joint can fall within half a joint of the pipe's end: it is
                    // the pipe's end, not a joint, and is left out.
                    if k as f64 * s + DEFAULT_JOINT_LENGTH_M / 2.0 < length_m {
                        features.push(feature(FeatureKind::Joint, id, k as f64 * s, None, None, None, length_m, &table, source, base_dir)?);
                    }
                    k += 1;
                }
            }
            features.sort_by(|a, b| a.at_m.total_cmp(&b.at_m));
            for w in features.windows(2) {
                if w[1].at_m - w[1].length_m / 2.0 < w[0].at_m + w[0].length_m / 2.0 {
                    return Err(err(table, "features", format!("features `{}` and `{}` overlap", w[0].id, w[1].id)));
                }
            }
            let e = graph.add_edge(from, to, Pipe { id: p.id.clone(), from, to, length_m, diameter_m, loss_multiplier, features });
            pipes_by_id.insert(p.id.clone(), e);
        }
        for idx in graph.node_indices() {
            check_degree(&graph, idx, source)?;
        }
        let mut net = Network {
            name: layout.name,
            description: layout.description,
            source: source.to_string(),
            medium,
            graph,
            limits,
            warnings,
            route_spec: layout.route,
            nodes_by_id,
            pipes_by_id,
        };
        let route = net.default_route()?;
        let manholes = net.graph.node_weights().filter(|n| n.kind == NodeKind::Manhole).count();
        if net.route_spec.is_none() && manholes < 2 {
            let label = route.label(&net);
            net.warnings.push(format!(
                "{source}: no [route] table and fewer than two manholes: the default route runs between pipe ends ({label}); add a [route] table to choose"
            ));
        }
        Ok(net)
    }

    /// The node with this id.
    pub fn node(&self, id: &str) -> Option<NodeIndex> {
        self.nodes_by_id.get(id).copied()
    }

    /// The pipe with this id.
    pub fn pipe(&self, id: &str) -> Option<EdgeIndex> {
        self.pipes_by_id.get(id).copied()
    }

    /// Node ids, sorted, for messages.
    pub fn node_ids(&self) -> String {
        sorted_keys(&self.nodes_by_id)
    }

    /// The route named in the layout, or else the longest manhole-to-manhole route.
    pub fn default_route(&self) -> Result<Route> {
        match &self.route_spec {
            Some(spec) => Route::from_spec(self, spec, &format!("{}: [route]", self.source)),
            None => Route::longest_between_manholes(self),
        }
    }

    /// Whether the layout named its route.
    pub fn has_route_spec(&self) -> bool {
        self.route_spec.is_some()
    }
}

fn sorted_keys<V>(m: &HashMap<String, V>) -> String {
    let mut k: Vec<&str> = m.keys().map(String::as_str).collect();
    k.sort_unstable();
    k.join(", ")
}

fn kind_name(k: FeatureKind) -> &'static str {
    match k {
        FeatureKind::Joint => "joint",
        FeatureKind::Blockage => "blockage",
        FeatureKind::Bend => "bend",
    }
}

fn positive(v: f64, table: &str, field: &str, source: &str) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ConfigError::new(source, table, field, format!("must be a positive number, got {v}")).into())
    }
}

/// The air of a `[medium]` table: c from `speed_of_sound_mps` if given, else from the
/// temperature and humidity, which set every other property (their defaults otherwise).
fn check_medium(spec: &layout::MediumSpec, source: &str) -> Result<Medium> {
    let err = |field: &str, msg: String| SimError::from(ConfigError::new(source, "medium".to_string(), field, msg));
    let t = spec.temperature_c.unwrap_or(DEFAULT_TEMPERATURE_C);
    if !(t.is_finite() && (-50.0..=100.0).contains(&t)) {
        return Err(err(
            "temperature_c",
            format!("must be an air temperature between −50 and 100 °C (where the air's fits hold), got {t}"),
        ));
    }
    let h = spec.relative_humidity.unwrap_or(DEFAULT_RELATIVE_HUMIDITY);
    if !(0.0..=1.0).contains(&h) {
        return Err(err("relative_humidity", format!("must be a fraction between 0 and 1 (not a percentage), got {h}")));
    }
    Ok(match (spec.speed_of_sound_mps, spec.temperature_c) {
        (Some(c), _) => {
            if !(c.is_finite() && c > 0.0) {
                return Err(err("speed_of_sound_mps", format!("must be a positive number of m/s, got {c}")));
            }
            Medium::with_speed_of_sound(c, t, h)
        }
        (None, Some(_)) => Medium::from_temperature(t, h),
        (None, None) => Medium::with_speed_of_sound(DEFAULT_SPEED_OF_SOUND_MPS, t, h),
    })
}

fn reflection(r: &ReflectionSpec, table: &str, source: &str, base_dir: &Path) -> Result<Reflection> {
    match r {
        ReflectionSpec::Value(v) => {
            if v.is_finite() && v.abs() <= 1.0 {
                Ok(Reflection::Constant(*v))
            } else {
                Err(ConfigError::new(source, table, "reflection", format!("a reflection coefficient must lie in [−1, 1], got {v}")).into())
            }
        }
        ReflectionSpec::Table(file) => {
            let path: PathBuf = base_dir.join(file);
            let text = localize::files::read_text(&path)
                .map_err(|e| ConfigError::new(source, table, "reflection", format!("cannot read the table: {e}")))?;
            Ok(Reflection::Table(Arc::new(ReflectionTable::parse(&text, &path.display().to_string(), table, "reflection")?)))
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn feature(
    kind: FeatureKind,
    id: String,
    at_m: f64,
    open_area_ratio: Option<f64>,
    length: Option<f64>,
    refl: Option<&ReflectionSpec>,
    pipe_length_m: f64,
    table: &str,
    source: &str,
    base_dir: &Path,
) -> Result<Feature> {
    let err = |field: &str, m: String| -> SimError { ConfigError::new(source, table, field, m).into() };
    let (default_open, default_len) = match kind {
        FeatureKind::Joint => (DEFAULT_JOINT_OPEN_AREA, DEFAULT_JOINT_LENGTH_M),
        FeatureKind::Blockage => (DEFAULT_BLOCKAGE_OPEN_AREA, DEFAULT_BLOCKAGE_LENGTH_M),
        FeatureKind::Bend => {
            if open_area_ratio.is_some() || length.is_some() {
                return Err(err("open_area_ratio", "a bend has no open_area_ratio or length_m".into()));
            }
            (1.0, 0.0)
        }
    };
    let open = open_area_ratio.unwrap_or(default_open);
    if !(open.is_finite() && open > 0.0 && open <= 1.0) {
        return Err(err("open_area_ratio", format!("must lie in (0, 1], got {open}")));
    }
    let length_m = length.unwrap_or(default_len);
    if !(length_m.is_finite() && length_m >= 0.0) || (kind != FeatureKind::Bend && length_m == 0.0) {
        return Err(err("length_m", format!("must be a positive number of m, got {length_m}")));
    }
    if !(at_m.is_finite() && at_m - length_m / 2.0 > 0.0 && at_m + length_m / 2.0 < pipe_length_m) {
        return Err(err(
            "at_m",
            format!("the feature `{id}` (centre {at_m} m, length {length_m} m) must lie inside its pipe, which is {pipe_length_m} m long"),
        ));
    }
    let reflection = refl.map(|r| reflection(r, table, source, base_dir)).transpose()?;
    Ok(Feature { id, kind, at_m, open_area_ratio: open, length_m, reflection })
}

fn check_degree(graph: &UnGraph<Node, Pipe>, idx: NodeIndex, source: &str) -> Result<()> {
    let node = &graph[idx];
    let table = format!("nodes.\"{}\"", node.id);
    let degree = graph.edges(idx).count();
    let ok = match node.kind {
        NodeKind::ClosedEnd | NodeKind::OpenEnd => degree == 1,
        NodeKind::Bend => degree == 2,
        NodeKind::Junction => degree >= 2,
        NodeKind::Manhole => degree >= 1,
    };
    if !ok {
        let expected = match node.kind {
            NodeKind::ClosedEnd | NodeKind::OpenEnd => "exactly one pipe",
            NodeKind::Bend => "exactly two pipes",
            NodeKind::Junction => "two or more pipes",
            NodeKind::Manhole => "at least one pipe",
        };
        return Err(ConfigError::new(
            source,
            table,
            "kind",
            format!("a {:?} node takes {expected}, but {degree} pipe(s) meet `{}`", node.kind, node.id),
        )
        .into());
    }
    if node.kind == NodeKind::Bend {
        let d: Vec<f64> = graph.edges(idx).map(|e| e.weight().diameter_m).collect();
        if (d[0] - d[1]).abs() > 1e-9 {
            return Err(ConfigError::new(
                source,
                table,
                "kind",
                format!(
                    "a bend joins two pipes of equal diameter, got {} m and {} m (use a junction for a change of diameter)",
                    d[0], d[1]
                ),
            )
            .into());
        }
    }
    Ok(())
}
