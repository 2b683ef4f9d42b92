//! `echopipe network`: summary and drawing of a layout.

use crate::plot;
use std::path::PathBuf;

/// Arguments of `echopipe network`.
#[derive(clap::Args)]
pub struct Args {
    /// Layout file (TOML), e.g. networks/street.toml, or a shipped layout by name (`street`).
    #[arg(required_unless_present = "list")]
    pub network: Option<PathBuf>,
    /// List the shipped layouts (usable by name wherever a layout is asked for).
    #[arg(long)]
    pub list: bool,
    /// Also draw the layout (plan coordinates) as this SVG file, and as PNG beside it.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Write --svg even over a file of a dataset.
    #[arg(long)]
    pub force: bool,
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(svg) = &a.svg {
        localize::dataset::folder::check_output_file(svg, a.force)?;
        localize::dataset::folder::check_output_file(&svg.with_extension("png"), a.force)?;
    }
    let Some(path) = &a.network else {
        for (name, text) in sim::network::shipped::SHIPPED {
            let description = sim::scenario::Scenario::from_toml(text, name, std::path::Path::new("."))
                .map(|sc| sc.network.description)
                .unwrap_or_default();
            crate::say!("{name:14} {description}");
        }
        return Ok(());
    };
    let sc = super::load_scenario(path)?;
    let net = &sc.network;
    let g = &net.graph;
    crate::say!("{} — {}", net.name, net.description);
    crate::say!("speed of sound {:.1} m/s; {} nodes, {} pipes", net.medium.speed_of_sound_mps, g.node_count(), g.edge_count());
    for n in g.node_indices() {
        let node = &g[n];
        let pipes: Vec<&str> = g.edges(n).map(|e| e.weight().id.as_str()).collect();
        crate::say!("  node {:<8} {:<11} pipes: {}", node.id, node.kind.name(), pipes.join(", "));
    }
    for e in g.edge_references() {
        let p = e.weight();
        crate::say!(
            "  pipe {:<8} {} → {}  {:.2} m, Ø {:.0} mm, {} feature(s)",
            p.id,
            g[p.from].id,
            g[p.to].id,
            p.length_m,
            p.diameter_m * 1000.0,
            p.features.len()
        );
    }
    let route = net.default_route()?;
    crate::say!("route {} ({:.2} m); map along it:", route.label(net), route.length_m);
    for f in route.map(net).features {
        crate::say!("  x = {:>7.2} m  l = {:>5.2} m  {}", f.position_m, f.lateral_length_m, f.id);
    }
    if let Some(svg) = a.svg {
        super::ensure_parent(&svg)?;
        plot::svg_and_png(&svg, |p| plot::layout::draw(net, &route, p))?;
        crate::say!("drew {} and {}", svg.with_extension("svg").display(), svg.with_extension("png").display());
    }
    Ok(())
}
