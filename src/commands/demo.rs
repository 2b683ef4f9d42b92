//! `echopipe demo`: the whole system on the shipped lab network.

use std::path::PathBuf;

/// Arguments of `echopipe demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
}

/// Runs the demo.
pub fn run(a: Args) -> anyhow::Result<()> {
    let net = super::load_network(std::path::Path::new("networks/lab.toml"))?;
    let route = net.default_route()?;
    super::ensure_dir(&a.out)?;
    crate::plot::layout::draw(&net, &route, &a.out.join("network.svg"))?;
    Ok(())
}
