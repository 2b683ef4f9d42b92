//! One module per subcommand.

pub mod bench;
pub mod compare;
pub mod demo;
pub mod detect;
pub mod generate;
pub mod ir;
pub mod localize;
pub mod merge;
pub mod network;
pub mod simulate;
pub mod study;
pub mod sweep;

use anyhow::Context;
use sim::acoustics::settings::{JunctionModel, SynthesisMethod, SynthesisSettings};
use sim::network::layout::RouteSpec;
use sim::network::{Network, Route};
use sim::scenario::Scenario;
use std::path::Path;

/// How impulse responses are computed (see `sim::acoustics::settings::SynthesisMethod`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Enumerated paths up to the maximum order: fast, labelled, truncated.
    Paths,
    /// The exact frequency-domain network solver: every order, slower.
    Exact,
}

/// Options of the acoustic model shared by `ir` and `simulate`.
#[derive(clap::Args, Debug, Clone)]
pub struct AcousticsArgs {
    /// Impulse-response method (default: the layout's [synthesis] method, else paths).
    #[arg(long, value_enum)]
    pub method: Option<Method>,
    /// Radial sensor position as a share of the pipe radius, 0 (axis) to 1 (wall); off the
    /// axis the (1,1) mode adds dispersive clutter above its cut-on (default: the layout's, else 0).
    #[arg(long)]
    pub sensor_radius_ratio: Option<f64>,
    /// Model of plain three-way junctions: the plane-wave junction, or the T-joint with its
    /// acoustic masses (default: the layout's [synthesis] junction, else plane-wave).
    #[arg(long, value_enum)]
    pub junction: Option<Junction>,
}

/// `--junction` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Junction {
    /// Pressure continuity and flow conservation (the paper's model).
    PlaneWave,
    /// The same with the T-joint's shunt and series masses (Dubos et al. 1999).
    TJoint,
}

impl AcousticsArgs {
    /// Applies the options to a layout's synthesis settings.
    pub fn apply(&self, s: &mut SynthesisSettings) -> anyhow::Result<()> {
        if let Some(m) = self.method {
            s.method = match m {
                Method::Paths => SynthesisMethod::Paths,
                Method::Exact => SynthesisMethod::Exact,
            };
        }
        if let Some(r) = self.sensor_radius_ratio {
            anyhow::ensure!((0.0..=1.0).contains(&r), "--sensor-radius-ratio must lie in [0, 1] (0 on the axis, 1 at the wall), got {r}");
            s.sensor_radius_ratio = r;
        }
        if let Some(j) = self.junction {
            s.junction = match j {
                Junction::PlaneWave => JunctionModel::PlaneWave,
                Junction::TJoint => JunctionModel::TJoint,
            };
        }
        Ok(())
    }
}

/// Reads a layout: a file, or a shipped layout by name (`lab`, `street`, …; see
/// `echopipe network --list`), built in so that it works from any directory. A path that
/// exists is always the file.
pub fn load_scenario(path: &Path) -> anyhow::Result<Scenario> {
    let name = path.to_str().unwrap_or_default();
    let sc = if !path.exists()
        && let Some(text) = sim::network::shipped::text(name)
    {
        Scenario::from_toml(text, &format!("networks/{name}.toml, built in"), Path::new("."))?
    } else if !path.exists() && !name.contains('/') && !name.ends_with(".toml") {
        anyhow::bail!(
            "{name}: no such layout file, and no shipped layout of that name (they are: {})",
            sim::network::shipped::names().join(", ")
        );
    } else {
        Scenario::from_file(path)?
    };
    for w in &sc.network.warnings {
        eprintln!("warning: {w}");
    }
    Ok(sc)
}

/// The route given as `FROM..TO`, or the layout's default.
pub fn pick_route(net: &Network, spec: Option<&str>) -> anyhow::Result<Route> {
    match spec {
        None => Ok(net.default_route()?),
        Some(s) => {
            let (from, to) = s.split_once("..").with_context(|| format!("--route must look like FROM..TO (node ids), got `{s}`"))?;
            let spec = RouteSpec { from: Some(from.to_string()), to: Some(to.to_string()), pipes: None };
            Ok(Route::from_spec(net, &spec, "--route: [route]")?)
        }
    }
}

/// Creates the folder an output file goes into, if missing.
pub fn ensure_parent(file: &Path) -> anyhow::Result<()> {
    match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => ensure_dir(p),
        _ => Ok(()),
    }
}

/// Creates an output folder, if missing (a file in its place is an error).
pub fn ensure_dir(dir: &Path) -> anyhow::Result<()> {
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!("{}: the output folder is a file; give a folder", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the output folder", dir.display()))
}
