//! The TOML layout format, as serde structs that mirror the file one to one.
//!
//! These raw structs are what the user wrote; [`crate::network::Network::from_layout`] checks
//! them once and turns them into the validated model. The format, with units and defaults, is
//! documented for users in `networks/README.md`.

use crate::error::{Result, SimError};
use serde::{Deserialize, Serialize};

/// A whole layout file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// Short name of the network.
    #[serde(default)]
    pub name: String,
    /// Free text shown by `echopipe network`.
    #[serde(default)]
    pub description: String,
    /// The air in the pipes (default: 343 m/s).
    #[serde(default)]
    pub medium: MediumSpec,
    /// Junctions, manholes and pipe ends.
    #[serde(default)]
    pub nodes: Vec<NodeSpec>,
    /// Pipes between nodes.
    #[serde(default)]
    pub pipes: Vec<PipeSpec>,
    /// The route the robot drives (default: the longest manhole-to-manhole route).
    pub route: Option<RouteSpec>,
    /// Settings of the synthesizer, read by [`crate::acoustics::settings`] (the network does
    /// not look inside).
    pub synthesis: Option<toml::Table>,
    /// Survey settings, read by [`crate::robot::settings`].
    pub survey: Option<toml::Table>,
    /// Limits on the work the layout may ask for (default [`crate::limits::Limits::default`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<crate::limits::Limits>,
}

/// The `[medium]` table.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MediumSpec {
    /// Speed of sound in m/s. Overrides the speed the temperature and humidity give; the other
    /// properties of the air still follow them.
    pub speed_of_sound_mps: Option<f64>,
    /// Air temperature in °C (default 20), from which every property of the air follows
    /// (`network::medium`).
    pub temperature_c: Option<f64>,
    /// Relative humidity of the air, 0–1 (default 0.5).
    pub relative_humidity: Option<f64>,
}

/// Kinds of network node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeKind {
    /// A manhole shaft joining one or more pipes; strongly reflective.
    Manhole,
    /// A lateral connection (T or Y) or any parallel junction of pipes.
    Junction,
    /// A rigidly closed pipe end (R = +1).
    ClosedEnd,
    /// An unflanged open pipe end.
    OpenEnd,
    /// A corner between two pipes of the same diameter.
    Bend,
}

impl NodeKind {
    /// The name a layout file gives the kind.
    pub fn name(self) -> &'static str {
        match self {
            NodeKind::Manhole => "manhole",
            NodeKind::Junction => "junction",
            NodeKind::ClosedEnd => "closed_end",
            NodeKind::OpenEnd => "open_end",
            NodeKind::Bend => "bend",
        }
    }
}

/// A reflection-coefficient override: a number in [−1, 1] or a table file
/// (CSV `frequency_hz,magnitude,phase_rad`, path relative to the layout file).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum ReflectionSpec {
    /// A frequency-independent coefficient.
    Value(f64),
    /// A frequency table.
    Table(String),
}

/// One `[[nodes]]` entry.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// Unique id.
    pub id: String,
    /// What the node is.
    pub kind: NodeKind,
    /// Plan coordinates in m, for drawing only.
    pub position: Option<[f64; 2]>,
    /// Manhole shaft diameter in m (manholes only; default 1.2 m).
    pub diameter_m: Option<f64>,
    /// Open ends only: flanged (true) or unflanged (false, the default).
    pub flanged: Option<bool>,
    /// Junctions only: `"T"` (90°) or `"Y"` (45°). Identical in plane-wave theory; kept as a label.
    pub shape: Option<String>,
    /// Overrides the physics default.
    pub reflection: Option<ReflectionSpec>,
}

/// Kinds of feature placed along a pipe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureKind {
    /// A seam between two pipe sections: a very weak short constriction.
    Joint,
    /// A partial obstruction: a short segment of reduced area.
    Blockage,
    /// A smooth bend inside one pipe.
    Bend,
}

/// One `[[pipes.features]]` entry.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Unique id (default: `<pipe>.<kind><n>`).
    pub id: Option<String>,
    /// What the feature is.
    pub kind: FeatureKind,
    /// Distance from the pipe's `from` node, in m.
    pub at_m: f64,
    /// Blockage/joint: open (unobstructed) area as a share of the pipe's area, in (0, 1].
    pub open_area_ratio: Option<f64>,
    /// Blockage/joint: axial length of the obstruction in m.
    pub length_m: Option<f64>,
    /// Overrides the physics default.
    pub reflection: Option<ReflectionSpec>,
}

/// One `[[pipes]]` entry.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PipeSpec {
    /// Unique id.
    pub id: String,
    /// Node id at the start (positions along the pipe count from here).
    pub from: String,
    /// Node id at the end.
    pub to: String,
    /// Centre-line length in m.
    pub length_m: f64,
    /// Internal diameter in m (default 0.15 m).
    pub diameter_m: Option<f64>,
    /// Multiplier on the viscothermal attenuation (default 1; rough or wet pipes lose more).
    pub loss_multiplier: Option<f64>,
    /// Places a joint every so many metres from the start (sections of this length).
    pub joint_spacing_m: Option<f64>,
    /// Features along the pipe.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub features: Vec<FeatureSpec>,
}

/// The `[route]` table: by end nodes (shortest path) or as a list of pipes.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RouteSpec {
    /// Start node id.
    pub from: Option<String>,
    /// End node id.
    pub to: Option<String>,
    /// Pipe ids in driving order (alternative to from/to).
    pub pipes: Option<Vec<String>>,
}

/// Reads one of the tables a layout keeps raw (`[synthesis]`, `[survey]`) into the struct of the
/// module that owns it: its defaults when the layout has none; `file` and the table's `name`
/// in the error.
pub fn read_table<T: serde::de::DeserializeOwned + Default>(table: Option<&toml::Table>, file: &str, name: &str) -> Result<T> {
    match table {
        None => Ok(T::default()),
        Some(t) => {
            t.clone().try_into().map_err(|e: toml::de::Error| SimError::Parse { file: file.to_string(), message: format!("[{name}]: {e}") })
        }
    }
}
