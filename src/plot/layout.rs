//! Plan drawing of a network (`echopipe network --svg`).

use petgraph::visit::EdgeRef;
use plotters::prelude::*;
use sim::network::{Network, Route};
use std::path::Path;

/// Draws the layout: pipes as lines (the route thicker), nodes labelled. Nodes without plan
/// coordinates are placed along a line, in order.
pub fn draw(net: &Network, route: &Route, path: &Path) -> anyhow::Result<()> {
    let g = &net.graph;
    let pos: Vec<(f64, f64)> =
        g.node_indices().map(|n| g[n].position.map(|p| (p[0], p[1])).unwrap_or((n.index() as f64 * 10.0, -5.0))).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &pos {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = 0.1 * (x1 - x0).max(y1 - y0).max(1.0);
    crate::draw_to!(path, (900, 600), |root| {
        root.fill(&WHITE).map_err(super::pe)?;
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{} — route {}", net.name, route.label(net)), ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad))
            .map_err(super::pe)?;
        chart.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw().map_err(super::pe)?;
        for e in g.edge_references() {
            let (a, b) = (pos[e.source().index()], pos[e.target().index()]);
            let on = route.contains(e.id());
            let style = ShapeStyle {
                color: if on { super::colour(0).to_rgba() } else { super::colour(4).to_rgba() },
                filled: false,
                stroke_width: if on { 4 } else { 2 },
            };
            chart.draw_series(std::iter::once(PathElement::new(vec![a, b], style))).map_err(super::pe)?;
        }
        for n in g.node_indices() {
            let p = pos[n.index()];
            chart.draw_series(std::iter::once(Circle::new(p, 5, super::colour(1).filled()))).map_err(super::pe)?;
            chart.draw_series(std::iter::once(Text::new(g[n].id.clone(), p, ("sans-serif", 14)))).map_err(super::pe)?;
        }
    })
}
