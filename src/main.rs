//! `echopipe`: the command-line program of EchoPipe.
//!
//! Simulate acoustic echoes in buried pipe networks, turn recordings into echo distances, and
//! localize a robot from them. Run `echopipe --help` for the commands.
//!
//! Crates chosen for the front end (the libraries stay free of them): clap for argument
//! parsing and help, indicatif for progress bars, plotters (pure Rust backends, a font shipped
//! in `assets/`) for SVG and PNG pictures, anyhow for error context.

mod commands;
mod output;
mod progress;

use echopipe::plot;

use clap::{Parser, Subcommand};

/// Acoustic echo simulation and localization for robots in buried pipe networks.
#[derive(Parser)]
#[command(name = "echopipe", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the whole system on the shipped lab network and print a summary.
    Demo(commands::demo::Args),
    /// Print a summary of a network layout, or draw it.
    Network(commands::network::Args),
    /// Write the impulse response and labelled arrivals at one position of a route.
    Ir(commands::ir::Args),
    /// Simulate a robot survey: recordings, survey.toml and truth.json.
    Simulate(commands::simulate::Args),
    /// Turn a survey's recordings into echo distances (echoes.json).
    Detect(commands::detect::Args),
    /// Draw a survey's impulse-response envelopes with detected echoes.
    PlotIr(commands::detect::PlotArgs),
    /// Studies: `sensing` (precision and recall against chirp duration and SNR).
    Study(commands::study::Args),
    /// Reproduce the paper's Figures 7 and 8 and the journal's Table II (error rates).
    Sweep(commands::sweep::Args),
    /// Write a generated layout (families: main, route, defects, mixed).
    Generate(commands::generate::Args),
    /// The end-to-end benchmark: simulate, detect and localize over layouts, seeds and settings.
    Bench(commands::bench::Args),
    /// Combine the output folders of a sharded `bench` or `sweep` run.
    Merge(commands::merge::Args),
    /// Compare two `bench` runs of the same surveys, survey by survey, with bootstrap intervals.
    Compare(commands::compare::Args),
    /// Localize the robot along the pipe from a survey's echoes and odometry.
    Localize(commands::localize::Args),
}

fn main() -> std::process::ExitCode {
    // Help and usage errors are printed here rather than by clap's `exit`, so that a closed
    // stdout ends the program as every other output does (status 141).
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            if let Err(io) = e.print()
                && io.kind() == std::io::ErrorKind::BrokenPipe
            {
                std::process::exit(output::BROKEN_PIPE_STATUS);
            }
            std::process::exit(e.exit_code());
        }
    };
    let result = match cli.command {
        Command::Demo(a) => commands::demo::run(a),
        Command::Network(a) => commands::network::run(a),
        Command::Ir(a) => commands::ir::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Detect(a) => commands::detect::run(a),
        Command::PlotIr(a) => commands::detect::run_plot(a),
        Command::Study(a) => commands::study::run(a),
        Command::Sweep(a) => commands::sweep::run(a),
        Command::Generate(a) => commands::generate::run(a),
        Command::Bench(a) => commands::bench::run(a),
        Command::Merge(a) => commands::merge::run(a),
        Command::Compare(a) => commands::compare::run(a),
        Command::Localize(a) => commands::localize::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
