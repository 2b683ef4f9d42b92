//! `echopipe generate`: a layout drawn by the generator (`sim::network::generate`), written as
//! a documented TOML file that loads like a hand-written one.

use localize::files::write_bytes_atomic;
use sim::network::generate::{CheckedGenerator, Family, GeneratorSettings, LateralEnds, Span};
use sim::scenario::Scenario;
use std::path::PathBuf;

/// The generator's options, shared by `generate` and `bench`.
#[derive(clap::Args, Debug, Clone)]
pub struct GeneratorArgs {
    /// Layout family: main (laterals on a straight main), route (through intermediate manholes,
    /// the diameter changing at each), defects (bends and blockages, closed or open ends), or
    /// mixed (each layout one of the three).
    #[arg(long, default_value = "main", value_parser = parse_family)]
    pub family: Family,
    /// Length of the main, m, as MIN..MAX or one value.
    #[arg(long, value_parser = parse_span_f)]
    pub length: Option<Span<f64>>,
    /// Laterals on the main, as MIN..MAX or one number (route and defects: at most two).
    #[arg(long, value_parser = parse_span_u)]
    pub laterals: Option<Span<u32>>,
    /// Lateral lengths, m, as MIN..MAX or one value.
    #[arg(long, value_parser = parse_span_f)]
    pub lateral_length: Option<Span<f64>>,
    /// Far ends of laterals: closed, open or mixed.
    #[arg(long, value_parser = parse_ends)]
    pub lateral_ends: Option<LateralEnds>,
    /// Joint spacing along the pipes, m (0: no joints; default: none, 2.4 or 3.6 at random).
    #[arg(long)]
    pub joint_spacing: Option<f64>,
    /// Intermediate manholes of the route family, as MIN..MAX or one number.
    #[arg(long, value_parser = parse_span_u)]
    pub manholes: Option<Span<u32>>,
    /// Bends of the defects family, as MIN..MAX or one number.
    #[arg(long, value_parser = parse_span_u)]
    pub bends: Option<Span<u32>>,
    /// Blockages of the defects family, as MIN..MAX or one number.
    #[arg(long, value_parser = parse_span_u)]
    pub blockages: Option<Span<u32>>,
}

impl GeneratorArgs {
    /// The checked generator settings.
    pub fn checked(&self) -> anyhow::Result<CheckedGenerator> {
        let d = GeneratorSettings::default();
        GeneratorSettings {
            family: self.family,
            main_length_m: self.length.unwrap_or(d.main_length_m),
            laterals: self.laterals.unwrap_or(d.laterals),
            lateral_length_m: self.lateral_length.unwrap_or(d.lateral_length_m),
            lateral_ends: self.lateral_ends.unwrap_or(d.lateral_ends),
            joint_spacing_m: self.joint_spacing,
            random_joints: self.joint_spacing.is_none(),
            intermediate_manholes: self.manholes.unwrap_or(d.intermediate_manholes),
            bends: self.bends.unwrap_or(d.bends),
            blockages: self.blockages.unwrap_or(d.blockages),
        }
        .check()
        .map_err(|e| anyhow::anyhow!("--{e}"))
    }
}

fn parse_family(s: &str) -> Result<Family, String> {
    Family::from_name(s).ok_or_else(|| format!("unknown family `{s}`; the families are: {}", Family::ALL.map(|f| f.name()).join(", ")))
}

fn parse_ends(s: &str) -> Result<LateralEnds, String> {
    match s {
        "closed" => Ok(LateralEnds::Closed),
        "open" => Ok(LateralEnds::Open),
        "mixed" => Ok(LateralEnds::Mixed),
        _ => Err(format!("unknown lateral ends `{s}`; expected closed, open or mixed")),
    }
}

fn parse_span<T: std::str::FromStr + Copy>(s: &str) -> Result<Span<T>, String> {
    let one = |v: &str| v.trim().parse::<T>().map_err(|_| format!("expected a number or MIN..MAX, got `{s}`"));
    match s.split_once("..") {
        Some((a, b)) => Ok(Span::new(one(a)?, one(b)?)),
        None => {
            let v = one(s)?;
            Ok(Span::new(v, v))
        }
    }
}

fn parse_span_f(s: &str) -> Result<Span<f64>, String> {
    parse_span(s)
}

fn parse_span_u(s: &str) -> Result<Span<u32>, String> {
    parse_span(s)
}

/// Arguments of `echopipe generate`.
#[derive(clap::Args)]
pub struct Args {
    /// The layout file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Which layout of the seed's sequence (the benchmark's layout N is index N).
    #[arg(long, default_value_t = 0)]
    pub index: u64,
    /// Replace the file if it exists.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub generator: GeneratorArgs,
}

/// Runs the command.
pub fn run(a: Args) -> anyhow::Result<()> {
    let g = a.generator.checked()?;
    localize::dataset::folder::check_output_file(&a.out, a.force)?;
    if a.out.exists() && !a.force {
        anyhow::bail!("{}: exists; choose another file or pass --force to replace it", a.out.display());
    }
    if let Some(parent) = a.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        super::ensure_dir(parent)?;
    }
    let layout = g.generate(a.seed, a.index);
    // What is written must load: check it as the loader will see it.
    let sc = Scenario::from_toml(&layout.text, &a.out.display().to_string(), std::path::Path::new("."))?;
    let net = &sc.network;
    write_bytes_atomic(&a.out, layout.text.as_bytes())?;
    let route = net.default_route()?;
    crate::say!("{} ({}): {}", a.out.display(), layout.family.name(), net.description);
    crate::say!("route {} of {:.1} m, {} features on its map", route.label(net), route.length_m, route.map(net).features.len());
    Ok(())
}
