//! One module per subcommand.

pub mod demo;
pub mod detect;
pub mod ir;
pub mod localize;
pub mod network;
pub mod simulate;
pub mod study;
pub mod sweep;

use anyhow::Context;
use sim::network::layout::RouteSpec;
use sim::network::{Network, Route};
use std::path::Path;

/// Reads a layout, with the file named in any error.
pub fn load_network(path: &Path) -> anyhow::Result<Network> {
    Network::from_file(path).map_err(anyhow::Error::from)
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

/// Creates an output folder, refusing a path that is a file.
pub fn ensure_dir(dir: &Path) -> anyhow::Result<()> {
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!("{}: the output folder is a file; give a folder", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the output folder", dir.display()))
}
