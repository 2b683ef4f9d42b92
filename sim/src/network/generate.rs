//! Generated layouts: pipe networks a utility engineer would draw, for benchmarks on layouts
//! nobody tuned to.
//!
//! Four families, each seeded and deterministic (one `ChaCha8Rng` stream per layout):
//! * [`Family::Main`]: a straight main between two manholes with 0–6 laterals (T or Y, closed or
//!   open far ends, 0.5–12 m long, 100–300 mm but never wider than the main), and joints at a
//!   spacing;
//! * [`Family::Route`]: a route through one or more intermediate manholes, the diameter changing
//!   at each, with a few laterals on the way;
//! * [`Family::Defects`]: a main with bends and blockages and closed, open or manhole ends;
//! * [`Family::Mixed`]: each layout drawn from one of the three above.
//!
//! The result is a [`Layout`] (the TOML format's own structs) and its text with a comment header
//! saying how it was made; it loads through `scenario::Scenario::from_toml` like any hand-written
//! layout. Plan coordinates are filled in so that `echopipe network --svg` draws it.

use super::layout::{FeatureKind, FeatureSpec, Layout, MediumSpec, NodeKind, NodeSpec, PipeSpec, RouteSpec};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A layout family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// A straight main between two manholes, with laterals and joints.
    Main,
    /// A route through intermediate manholes with a change of diameter at each.
    Route,
    /// A main with bends and blockages, with closed, open or manhole ends.
    Defects,
    /// Each layout one of the three above.
    Mixed,
}

impl Family {
    /// Every family, as named on the command line.
    pub const ALL: [Family; 4] = [Family::Main, Family::Route, Family::Defects, Family::Mixed];

    /// The name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Family::Main => "main",
            Family::Route => "route",
            Family::Defects => "defects",
            Family::Mixed => "mixed",
        }
    }

    /// Parses a name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == s)
    }
}

/// What the far end of a lateral is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LateralEnds {
    /// Blocked (R = +1), as in the paper's experiments.
    Closed,
    /// Open (R ≈ −1 at low frequency): a lateral that runs on to a house drain.
    Open,
    /// Each lateral closed or open at random.
    Mixed,
}

/// An inclusive range of values, drawn uniformly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span<T> {
    /// Smallest value.
    pub min: T,
    /// Largest value.
    pub max: T,
}

impl<T> Span<T> {
    /// The range min..=max.
    pub const fn new(min: T, max: T) -> Self {
        Self { min, max }
    }
}

/// Settings of the generator. Every family reads the fields that concern it.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneratorSettings {
    /// The family (default main).
    pub family: Family,
    /// Length of the main between its ends, m (default 20–45; the lab pipe is 27.6).
    pub main_length_m: Span<f64>,
    /// Laterals on the main (family main; default 0–6). The route and defects families add
    /// up to two per pipe, as many as this allows.
    pub laterals: Span<u32>,
    /// Lateral lengths, m (default 0.5–12).
    pub lateral_length_m: Span<f64>,
    /// Far ends of the laterals (default mixed).
    pub lateral_ends: LateralEnds,
    /// Joint spacing along every pipe, m; `None` for no joints, or a random choice of none,
    /// 2.4 m or 3.6 m per layout when `random_joints` is set (default: random).
    pub joint_spacing_m: Option<f64>,
    /// Draw the joint spacing at random (ignored when `joint_spacing_m` is set).
    pub random_joints: bool,
    /// Intermediate manholes (family route; default 1–3).
    pub intermediate_manholes: Span<u32>,
    /// Bends on the main (family defects; default 1–3).
    pub bends: Span<u32>,
    /// Blockages on the main (family defects; default 1–2).
    pub blockages: Span<u32>,
}

impl Default for GeneratorSettings {
    fn default() -> Self {
        Self {
            family: Family::Main,
            main_length_m: Span::new(20.0, 45.0),
            laterals: Span::new(0, 6),
            lateral_length_m: Span::new(0.5, 12.0),
            lateral_ends: LateralEnds::Mixed,
            joint_spacing_m: None,
            random_joints: true,
            intermediate_manholes: Span::new(1, 3),
            bends: Span::new(1, 3),
            blockages: Span::new(1, 2),
        }
    }
}

/// Generator settings whose ranges have been checked ([`GeneratorSettings::check`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedGenerator(GeneratorSettings);

/// Most laterals, manholes, bends or blockages one layout may have.
pub const MAX_COUNT: u32 = 50;
/// The longest main a generated layout may have, m.
pub const MAX_MAIN_LENGTH_M: f64 = 10_000.0;

impl GeneratorSettings {
    /// Checks the ranges; the message names the setting.
    pub fn check(self) -> Result<CheckedGenerator, String> {
        let span_f = |s: Span<f64>, name: &str, lo: f64, hi: f64| {
            if s.min.is_finite() && s.max.is_finite() && lo <= s.min && s.min <= s.max && s.max <= hi {
                Ok(())
            } else {
                Err(format!("{name}: expected MIN..MAX with {lo} ≤ MIN ≤ MAX ≤ {hi}, got {}..{}", s.min, s.max))
            }
        };
        let span_u = |s: Span<u32>, name: &str| {
            if s.min <= s.max && s.max <= MAX_COUNT {
                Ok(())
            } else {
                Err(format!("{name}: expected MIN..MAX with MIN ≤ MAX ≤ {MAX_COUNT}, got {}..{}", s.min, s.max))
            }
        };
        span_f(self.main_length_m, "main length", 8.0, MAX_MAIN_LENGTH_M)?;
        span_f(self.lateral_length_m, "lateral length", 0.2, 100.0)?;
        span_u(self.laterals, "laterals")?;
        span_u(self.intermediate_manholes, "intermediate manholes")?;
        span_u(self.bends, "bends")?;
        span_u(self.blockages, "blockages")?;
        if self.intermediate_manholes.min == 0 && self.family == Family::Route {
            return Err("intermediate manholes: the route family needs at least one".into());
        }
        if let Some(s) = self.joint_spacing_m
            && !(s.is_finite() && s >= 0.5)
        {
            return Err(format!("joint spacing: expected at least 0.5 m, got {s}"));
        }
        Ok(CheckedGenerator(self))
    }
}

/// A generated layout.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The family actually drawn (for `mixed`, one of the other three).
    pub family: Family,
    /// The layout.
    pub layout: Layout,
    /// The layout as TOML, with a comment header saying how it was made.
    pub text: String,
}

/// Standard internal diameters of sewer pipes, m.
const DIAMETERS_M: [f64; 4] = [0.1, 0.15, 0.225, 0.3];
/// Main-pipe diameters, m (laterals are drawn no wider than their main).
const MAIN_DIAMETERS_M: [f64; 3] = [0.15, 0.225, 0.3];
/// Laterals, bends and blockages keep this far from each other and from the ends, m: closer
/// than the front end's resolution (about 0.2 m) their echoes merge, and a robot must have
/// room to stop between them.
const MIN_SEPARATION_M: f64 = 1.5;

impl CheckedGenerator {
    /// The settings.
    pub fn settings(&self) -> &GeneratorSettings {
        &self.0
    }

    /// Layout `index` of the run seeded by `seed`: its own random stream, so a layout does not
    /// depend on how many others are generated. The stream also depends on the family asked
    /// for, so that layout `index` of one family is not a relative of the same index in
    /// another (they would share their main's length).
    pub fn generate(&self, seed: u64, index: u64) -> Generated {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let family_code = Family::ALL.iter().position(|&f| f == self.0.family).unwrap_or(0) as u64 + 1;
        rng.set_stream(index | family_code << 48);
        let s = &self.0;
        let family = match s.family {
            Family::Mixed => [Family::Main, Family::Route, Family::Defects][rng.random_range(0..3)],
            f => f,
        };
        // A mixed layout is named for the family it drew and for the mixture: the route
        // family's layout 0 of a seed and the mixture's are different layouts, and a name
        // identifies a layout across runs (`echopipe compare` pairs surveys by it).
        let name = match s.family {
            Family::Mixed => format!("mixed-{}-s{seed}-{index:03}", family.name()),
            _ => format!("{}-s{seed}-{index:03}", family.name()),
        };
        let mut b = Builder::new(s, &mut rng);
        let summary = match family {
            Family::Route => b.route(),
            Family::Defects => b.defects(),
            _ => b.main(),
        };
        let layout = b.finish(name.clone(), summary.clone());
        let body = toml::to_string(&layout).unwrap_or_else(|e| format!("# serialisation failed: {e}\n"));
        let text = format!(
            "# Generated by EchoPipe {} (`echopipe generate --family {} --seed {seed}`, layout {index}).\n# {summary}\n# The format is documented in networks/README.md; copy and edit freely.\n\n{body}",
            env!("CARGO_PKG_VERSION"),
            s.family.name(),
        );
        Generated { family, layout, text }
    }
}

/// Positions along a pipe of `n` items at least `sep` apart and from either end, or fewer if
/// they do not fit.
fn spread(rng: &mut impl Rng, length: f64, n: u32, sep: f64) -> Vec<f64> {
    let fit = (((length - 2.0 * sep) / sep).floor() + 1.0).max(0.0) as u32;
    let n = n.min(fit);
    if n == 0 {
        return Vec::new();
    }
    let slack = length - 2.0 * sep - (n - 1) as f64 * sep;
    let mut u: Vec<f64> = (0..n).map(|_| rng.random::<f64>() * slack).collect();
    u.sort_by(f64::total_cmp);
    u.iter().enumerate().map(|(i, v)| round(sep + i as f64 * sep + v, 0.1)).collect()
}

/// `v` rounded to a multiple of `step` (0.1, 0.01, …), by dividing by the integer 1/step so
/// that the result is the double nearest the decimal (2.8, not 2.8000000000000003).
fn round(v: f64, step: f64) -> f64 {
    let inv = (1.0 / step).round();
    (v * inv).round() / inv
}

fn draw_f(rng: &mut impl Rng, s: Span<f64>, step: f64) -> f64 {
    round(s.min + rng.random::<f64>() * (s.max - s.min), step).clamp(s.min, s.max)
}

fn draw_u(rng: &mut impl Rng, s: Span<u32>) -> u32 {
    rng.random_range(s.min..=s.max)
}

/// One lateral or defect along the main: where (m from the main's start) and what.
#[derive(Debug, Clone)]
enum Item {
    Lateral { length_m: f64, diameter_m: f64, shape: &'static str, open: bool },
    Bend { turn_rad: f64 },
    Blockage { open_area_ratio: f64, length_m: f64 },
    Manhole { next_diameter_m: f64 },
}

struct Builder<'a, R: Rng> {
    s: &'a GeneratorSettings,
    rng: &'a mut R,
    nodes: Vec<NodeSpec>,
    pipes: Vec<PipeSpec>,
    joints: Option<f64>,
    start_kind: NodeKind,
    end_kind: NodeKind,
}

impl<'a, R: Rng> Builder<'a, R> {
    fn new(s: &'a GeneratorSettings, rng: &'a mut R) -> Self {
        let joints = match (s.joint_spacing_m, s.random_joints) {
            (Some(v), _) if v > 0.0 => Some(v),
            (Some(_), _) | (None, false) => None,
            (None, true) => [None, Some(2.4), Some(3.6)][rng.random_range(0..3)],
        };
        Self { s, rng, nodes: Vec::new(), pipes: Vec::new(), joints, start_kind: NodeKind::Manhole, end_kind: NodeKind::Manhole }
    }

    fn lateral(&mut self, main_d: f64) -> Item {
        let fits: Vec<f64> = DIAMETERS_M.iter().copied().filter(|&d| d <= main_d + 1e-9).collect();
        let open = match self.s.lateral_ends {
            LateralEnds::Closed => false,
            LateralEnds::Open => true,
            LateralEnds::Mixed => self.rng.random::<bool>(),
        };
        Item::Lateral {
            length_m: draw_f(self.rng, self.s.lateral_length_m, 0.1),
            diameter_m: fits[self.rng.random_range(0..fits.len())],
            shape: if self.rng.random::<bool>() { "T" } else { "Y" },
            open,
        }
    }

    /// The main family: laterals along a straight main between manholes.
    fn main(&mut self) -> String {
        let length = draw_f(self.rng, self.s.main_length_m, 0.1);
        let d = MAIN_DIAMETERS_M[self.rng.random_range(0..MAIN_DIAMETERS_M.len())];
        let n = draw_u(self.rng, self.s.laterals);
        let at = spread(self.rng, length, n, MIN_SEPARATION_M);
        let items: Vec<(f64, Item)> = at.into_iter().map(|x| (x, self.lateral(d))).collect();
        let summary = format!("main: {length:.1} m of {:.0} mm between manholes, {} laterals{}", d * 1e3, items.len(), self.joint_note());
        self.lay(length, d, items);
        summary
    }

    /// The route family: pipes between manholes, changing diameter at each, a few laterals.
    fn route(&mut self) -> String {
        let length = draw_f(self.rng, self.s.main_length_m, 0.1);
        let k = draw_u(self.rng, self.s.intermediate_manholes);
        let mh = spread(self.rng, length, k, 4.0);
        let mut d = MAIN_DIAMETERS_M[self.rng.random_range(0..MAIN_DIAMETERS_M.len())];
        let d0 = d;
        let mut items: Vec<(f64, Item)> = Vec::new();
        for &x in &mh {
            let others: Vec<f64> = MAIN_DIAMETERS_M.iter().copied().filter(|&v| v != d).collect();
            d = others[self.rng.random_range(0..others.len())];
            items.push((x, Item::Manhole { next_diameter_m: d }));
        }
        self.add_laterals(length, &mut items, d0.min(d));
        let laterals = items.iter().filter(|i| matches!(i.1, Item::Lateral { .. })).count();
        let summary = format!(
            "route: {length:.1} m through {} intermediate manhole(s), starting at {:.0} mm, {laterals} laterals{}",
            mh.len(),
            d0 * 1e3,
            self.joint_note()
        );
        self.lay(length, d0, items);
        summary
    }

    /// The defects family: bends and blockages, closed, open or manhole ends, a few laterals.
    fn defects(&mut self) -> String {
        let length = draw_f(self.rng, self.s.main_length_m, 0.1);
        let d = MAIN_DIAMETERS_M[self.rng.random_range(0..MAIN_DIAMETERS_M.len())];
        let ends = [NodeKind::Manhole, NodeKind::ClosedEnd, NodeKind::OpenEnd];
        self.start_kind = ends[self.rng.random_range(0..3)];
        self.end_kind = ends[self.rng.random_range(0..3)];
        let (nb, nk) = (draw_u(self.rng, self.s.bends), draw_u(self.rng, self.s.blockages));
        let at = spread(self.rng, length, nb + nk, MIN_SEPARATION_M);
        // Which of the positions are bends: a random choice of nb of them.
        let mut kinds: Vec<bool> = (0..at.len()).map(|i| i < nb as usize).collect();
        for i in (1..kinds.len()).rev() {
            kinds.swap(i, self.rng.random_range(0..=i));
        }
        let mut items: Vec<(f64, Item)> = Vec::new();
        for (&x, &bend) in at.iter().zip(&kinds) {
            let item = if bend {
                let sign = if self.rng.random::<bool>() { 1.0 } else { -1.0 };
                Item::Bend { turn_rad: sign * (20.0 + self.rng.random::<f64>() * 70.0).to_radians() }
            } else {
                Item::Blockage {
                    open_area_ratio: round(0.2 + self.rng.random::<f64>() * 0.6, 0.05),
                    length_m: round(0.05 + self.rng.random::<f64>() * 0.35, 0.05),
                }
            };
            items.push((x, item));
        }
        self.add_laterals(length, &mut items, d);
        let count = |f: fn(&Item) -> bool| items.iter().filter(|i| f(&i.1)).count();
        let summary = format!(
            "defects: {length:.1} m of {:.0} mm, {} bend(s), {} blockage(s), {} lateral(s), ends {} and {}{}",
            d * 1e3,
            count(|i| matches!(i, Item::Bend { .. })),
            count(|i| matches!(i, Item::Blockage { .. })),
            count(|i| matches!(i, Item::Lateral { .. })),
            end_name(self.start_kind),
            end_name(self.end_kind),
            self.joint_note()
        );
        self.lay(length, d, items);
        summary
    }

    /// Adds up to two laterals (within the settings' count) where they keep clear of `items`.
    fn add_laterals(&mut self, length: f64, items: &mut Vec<(f64, Item)>, main_d: f64) {
        let n = draw_u(self.rng, Span::new(self.s.laterals.min.min(2), self.s.laterals.max.min(2)));
        for x in spread(self.rng, length, 3 * n, MIN_SEPARATION_M) {
            if items.iter().filter(|i| matches!(i.1, Item::Lateral { .. })).count() as u32 >= n {
                break;
            }
            if items.iter().all(|(y, _)| (x - y).abs() >= MIN_SEPARATION_M) {
                let lat = self.lateral(main_d);
                items.push((x, lat));
            }
        }
        items.sort_by(|a, b| a.0.total_cmp(&b.0));
    }

    fn joint_note(&self) -> String {
        self.joints.map(|s| format!(", joints every {s} m")).unwrap_or_default()
    }

    /// Lays the main from x = 0 to `length` with `items` at their positions, starting with
    /// diameter `d0`; fills in nodes, pipes and plan coordinates.
    fn lay(&mut self, length: f64, d0: f64, items: Vec<(f64, Item)>) {
        let (mut pos, mut dir) = ([0.0_f64, 0.0_f64], 0.0_f64);
        let mut prev = "START".to_string();
        self.nodes.push(end_node(&prev, self.start_kind, pos));
        let (mut last_x, mut d) = (0.0, d0);
        let mut features: Vec<FeatureSpec> = Vec::new();
        let mut side = 1.0;
        let (mut nl, mut nm, mut nb) = (0, 0, 0);
        for (x, item) in items {
            let id = match &item {
                Item::Lateral { .. } => {
                    nl += 1;
                    format!("J{nl}")
                }
                Item::Manhole { .. } => {
                    nm += 1;
                    format!("MH{nm}")
                }
                Item::Bend { .. } => {
                    nb += 1;
                    format!("B{nb}")
                }
                Item::Blockage { open_area_ratio, length_m } => {
                    features.push(FeatureSpec {
                        id: None,
                        kind: FeatureKind::Blockage,
                        at_m: clear_of_joints(round(x - last_x, 0.01), *length_m, self.joints),
                        open_area_ratio: Some(*open_area_ratio),
                        length_m: Some(*length_m),
                        reflection: None,
                    });
                    continue;
                }
            };
            let step = x - last_x;
            pos = [pos[0] + step * dir.cos(), pos[1] + step * dir.sin()];
            self.push_pipe(&prev, &id, step, d, std::mem::take(&mut features));
            match item {
                Item::Lateral { length_m, diameter_m, shape, open } => {
                    let angle = dir + side * if shape == "T" { std::f64::consts::FRAC_PI_2 } else { std::f64::consts::FRAC_PI_4 };
                    side = -side;
                    self.nodes.push(NodeSpec {
                        id: id.clone(),
                        kind: NodeKind::Junction,
                        position: Some([round(pos[0], 0.01), round(pos[1], 0.01)]),
                        diameter_m: None,
                        flanged: None,
                        shape: Some(shape.into()),
                        reflection: None,
                    });
                    let far = format!("{id}_end");
                    let far_pos = [pos[0] + length_m * angle.cos(), pos[1] + length_m * angle.sin()];
                    self.nodes.push(end_node(&far, if open { NodeKind::OpenEnd } else { NodeKind::ClosedEnd }, far_pos));
                    self.pipes.push(PipeSpec {
                        id: format!("lateral{nl}"),
                        from: id.clone(),
                        to: far,
                        length_m,
                        diameter_m: Some(diameter_m),
                        loss_multiplier: None,
                        joint_spacing_m: None,
                        features: Vec::new(),
                    });
                }
                Item::Manhole { next_diameter_m } => {
                    self.nodes.push(end_node(&id, NodeKind::Manhole, pos));
                    d = next_diameter_m;
                }
                Item::Bend { turn_rad } => {
                    self.nodes.push(end_node(&id, NodeKind::Bend, pos));
                    dir += turn_rad;
                }
                Item::Blockage { .. } => unreachable!("blockages are features, handled above"),
            }
            prev = id;
            last_x = x;
        }
        let step = length - last_x;
        pos = [pos[0] + step * dir.cos(), pos[1] + step * dir.sin()];
        self.push_pipe(&prev, "END", step, d, features);
        self.nodes.push(end_node("END", self.end_kind, pos));
    }

    fn push_pipe(&mut self, from: &str, to: &str, length: f64, d: f64, features: Vec<FeatureSpec>) {
        let k = self.pipes.iter().filter(|p| p.id.starts_with("main")).count() + 1;
        self.pipes.push(PipeSpec {
            id: format!("main{k}"),
            from: from.into(),
            to: to.into(),
            length_m: round(length, 0.01),
            diameter_m: Some(d),
            loss_multiplier: None,
            joint_spacing_m: self.joints.filter(|&s| s < length),
            features,
        });
    }

    fn finish(self, name: String, description: String) -> Layout {
        let mut survey = toml::Table::new();
        survey.insert("step_m".into(), toml::Value::Float(2.0));
        survey.insert("sigma_u_m".into(), toml::Value::Float(0.5));
        survey.insert("sigma_z_m".into(), toml::Value::Float(0.1));
        Layout {
            name,
            description,
            medium: MediumSpec { speed_of_sound_mps: Some(343.0), ..MediumSpec::default() },
            nodes: self.nodes,
            pipes: self.pipes,
            route: Some(RouteSpec { from: Some("START".into()), to: Some("END".into()), pipes: None }),
            synthesis: Default::default(),
            survey: Some(survey),
            limits: None,
        }
    }
}

/// Moves a blockage centred at `at` (m from its pipe's start) just clear of the nearest joint,
/// which would otherwise overlap it.
fn clear_of_joints(at: f64, length_m: f64, spacing: Option<f64>) -> f64 {
    let Some(s) = spacing else { return at };
    let joint = (at / s).round() * s;
    let clearance = length_m / 2.0 + 0.05;
    if joint > 0.0 && (at - joint).abs() < clearance {
        round(if at >= joint { joint + clearance } else { joint - clearance }, 0.01)
    } else {
        at
    }
}

fn end_name(k: NodeKind) -> &'static str {
    match k {
        NodeKind::ClosedEnd => "closed end",
        NodeKind::OpenEnd => "open end",
        _ => "manhole",
    }
}

fn end_node(id: &str, kind: NodeKind, pos: [f64; 2]) -> NodeSpec {
    NodeSpec {
        id: id.into(),
        kind,
        position: Some([round(pos[0], 0.01), round(pos[1], 0.01)]),
        diameter_m: None,
        flanged: None,
        shape: None,
        reflection: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::{DEFAULT_JOINT_LENGTH_M, Network};
    use std::path::Path;

    fn load(g: &Generated) -> Network {
        let layout: Layout = toml::from_str(&g.text).unwrap_or_else(|e| panic!("{}: {e}\n{}", g.layout.name, g.text));
        Network::from_layout(layout, &g.layout.name, Path::new(".")).unwrap_or_else(|e| panic!("{}: {e}\n{}", g.layout.name, g.text))
    }

    /// Ten layouts of each family from one seed: forty names, ten of them the mixture's.
    #[test]
    fn a_layouts_name_is_unique_across_families_for_one_seed_and_index() {
        let mut names = std::collections::BTreeMap::new();
        for family in Family::ALL {
            let g = GeneratorSettings { family, ..GeneratorSettings::default() }.check().unwrap();
            for index in 0..10 {
                let generated = g.generate(7, index);
                if let Some(other) = names.insert(generated.layout.name.clone(), generated.text.clone()) {
                    assert_eq!(other, generated.text, "two layouts named {}", generated.layout.name);
                }
            }
        }
        assert_eq!(names.len(), 40);
        assert!(names.keys().filter(|n| n.starts_with("mixed-")).count() == 10);
    }

    /// Every family, over many seeds, loads through the layout checks and gives a route between
    /// START and END whose map holds what the generator placed.
    #[test]
    fn generated_layouts_load_and_their_maps_hold_what_was_placed() {
        let (mut bends, mut joints) = (0, 0);
        for family in Family::ALL {
            let g = GeneratorSettings { family, ..GeneratorSettings::default() }.check().unwrap();
            for index in 0..40 {
                let gen_ = g.generate(7, index);
                let net = load(&gen_);
                let route = net.default_route().unwrap();
                let map = route.map(&net);
                let length: f64 = gen_.layout.pipes.iter().filter(|p| p.id.starts_with("main")).map(|p| p.length_m).sum();
                assert!((route.length_m - length).abs() < 1e-6, "{}: route {} vs main {length}", gen_.layout.name, route.length_m);
                let laterals = gen_.layout.pipes.iter().filter(|p| p.id.starts_with("lateral")).count();
                assert_eq!(map.features.iter().filter(|f| f.lateral_length_m > 0.0).count(), laterals, "{}", gen_.text);
                if gen_.family == Family::Main {
                    assert!(laterals <= 6);
                }
                // The minor reflectors are the route's bends, at the main pipes' summed lengths up to
                // them, and its joints, a whole number of spacings into their pipe; none is a feature.
                let (mut start, mut expected, mut bends_here) = (0.0, Vec::new(), 0);
                for p in gen_.layout.pipes.iter().filter(|p| p.id.starts_with("main")) {
                    if let Some(s) = p.joint_spacing_m {
                        expected.extend(
                            (1..).map(|k| k as f64 * s).take_while(|&a| a + DEFAULT_JOINT_LENGTH_M / 2.0 < p.length_m).map(|a| start + a),
                        );
                    }
                    start += p.length_m;
                    if gen_.layout.nodes.iter().any(|n| n.id == p.to && n.kind == NodeKind::Bend) {
                        expected.push(start);
                        bends_here += 1;
                    }
                }
                (bends, joints) = (bends + bends_here, joints + expected.len() - bends_here);
                expected.sort_by(f64::total_cmp);
                assert_eq!(map.minor_m.len(), expected.len(), "{}: {:?} vs {expected:?}", gen_.layout.name, map.minor_m);
                for (a, b) in map.minor_m.iter().zip(&expected) {
                    assert!((a - b).abs() < 1e-9, "{}: {:?} vs {expected:?}", gen_.layout.name, map.minor_m);
                }
                assert!(
                    !map.features.iter().any(|f| map.minor_m.iter().any(|&m| (f.position_m - m).abs() < 1e-9 && f.lateral_length_m == 0.0))
                );
            }
        }
        assert!(bends >= 10 && joints >= 10, "{bends} bends and {joints} joints: the check above needs both");
    }

    /// Same seed and index, same text; another index, another layout; the text round-trips
    /// through the serde structs.
    #[test]
    fn generation_is_deterministic_and_round_trips() {
        let g = GeneratorSettings { family: Family::Mixed, ..GeneratorSettings::default() }.check().unwrap();
        assert_eq!(g.generate(3, 5).text, g.generate(3, 5).text);
        assert_ne!(g.generate(3, 5).text, g.generate(3, 6).text);
        let a = g.generate(3, 5);
        let back: Layout = toml::from_str(&a.text).unwrap();
        assert_eq!(toml::to_string(&back).unwrap(), toml::to_string(&a.layout).unwrap());
        // Mixed draws every one of the other families.
        let drawn: std::collections::HashSet<Family> = (0..30).map(|i| g.generate(1, i).family).collect();
        assert_eq!(drawn.len(), 3);
    }

    #[test]
    fn the_route_family_changes_diameter_at_each_manhole_and_defects_have_bends_and_blockages() {
        let g = GeneratorSettings { family: Family::Route, ..GeneratorSettings::default() }.check().unwrap();
        for i in 0..20 {
            let l = g.generate(2, i).layout;
            let mains: Vec<&PipeSpec> = l.pipes.iter().filter(|p| p.id.starts_with("main")).collect();
            let manholes = l.nodes.iter().filter(|n| n.kind == NodeKind::Manhole).count();
            assert!(manholes >= 3, "two ends and at least one intermediate manhole");
            // Between consecutive main pipes that meet at a manhole, the diameter changes.
            for w in mains.windows(2) {
                let at_manhole = l.nodes.iter().any(|n| n.id == w[0].to && n.kind == NodeKind::Manhole);
                if at_manhole {
                    assert_ne!(w[0].diameter_m, w[1].diameter_m, "{}", l.name);
                }
            }
        }
        let g = GeneratorSettings { family: Family::Defects, ..GeneratorSettings::default() }.check().unwrap();
        let (mut bends, mut blockages) = (0, 0);
        for i in 0..20 {
            let l = g.generate(2, i).layout;
            bends += l.nodes.iter().filter(|n| n.kind == NodeKind::Bend).count();
            blockages += l.pipes.iter().flat_map(|p| &p.features).filter(|f| f.kind == FeatureKind::Blockage).count();
        }
        assert!(bends >= 20 && blockages >= 20, "{bends} bends, {blockages} blockages");
    }

    #[test]
    fn bad_ranges_are_refused_naming_the_setting() {
        let e = GeneratorSettings { laterals: Span::new(3, 1), ..GeneratorSettings::default() }.check().unwrap_err();
        assert!(e.contains("laterals") && e.contains("3..1"), "{e}");
        let e = GeneratorSettings { main_length_m: Span::new(5.0, 1e9), ..GeneratorSettings::default() }.check().unwrap_err();
        assert!(e.contains("main length"), "{e}");
        let e = GeneratorSettings { family: Family::Route, intermediate_manholes: Span::new(0, 2), ..GeneratorSettings::default() }
            .check()
            .unwrap_err();
        assert!(e.contains("at least one"), "{e}");
    }
}
