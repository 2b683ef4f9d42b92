//! `echopipe study`: detection precision and recall on a layout (default the lab network), as
//! one setting changes; the studies themselves are `evaluation::study`.

use evaluation::study::{DURATIONS_S, RADIAL_POSITIONS, SNRS_DB};
use localize::files::write_bytes_atomic;
use sim::robot::settings::SurveySettings;
use std::path::PathBuf;

/// The studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// Precision and recall against sensing duration and SNR (Fig. 4(b), 4(f)).
    Sensing,
    /// Precision and recall against the sensor's radial position, with and without the
    /// low-pass filter (Fig. 4(d)).
    SensorPosition,
}

/// Arguments of `echopipe study`.
#[derive(clap::Args)]
pub struct Args {
    /// Which study.
    #[arg(value_enum)]
    pub which: Which,
    /// Output folder for <study>.csv and <study>.svg.
    #[arg(long, default_value = "out/study")]
    pub out: PathBuf,
    /// Layout.
    #[arg(long, default_value = "networks/lab.toml")]
    pub network: PathBuf,
    /// SNR of the 1 s reference chirp in the duration study, dB.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub snr_db: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs the study.
pub fn run(a: Args) -> anyhow::Result<()> {
    anyhow::ensure!(a.snr_db.is_finite(), "--snr-db must be a number of dB");
    let sc = super::load_scenario(&a.network)?;
    localize::dataset::folder::check_output_folder(&a.out, false)?;
    super::ensure_dir(&a.out)?;
    let base = SurveySettings { seed: a.seed, ..sc.survey.clone() };
    match a.which {
        Which::Sensing => {
            let pb = crate::progress::bar((DURATIONS_S.len() + SNRS_DB.len()) as u64, "study");
            let rows = evaluation::study::sensing(&sc, &base, a.snr_db, &|| pb.inc(1)).map_err(anyhow::Error::msg)?;
            pb.finish_and_clear();
            crate::say!("| study | value | SNR (dB) | precision | recall |\n|---|---|---|---|---|");
            for r in &rows {
                crate::say!(
                    "| {} | {} | {:.1} | {:.3} | {:.3} |",
                    r.sweep.name(),
                    r.value,
                    r.snr_db,
                    r.score.precision(),
                    r.score.recall()
                );
            }
            write_bytes_atomic(&a.out.join("sensing.csv"), evaluation::study::sensing_csv(&rows).as_bytes())?;
            crate::plot::study::sensing(&rows, &a.out.join("sensing.svg"))?;
            crate::say!("wrote {}/sensing.csv and sensing.svg", a.out.display());
        }
        Which::SensorPosition => {
            let pb = crate::progress::bar(RADIAL_POSITIONS.len() as u64 * 2, "study");
            let study = evaluation::study::sensor_position(&sc, &base, &|| pb.inc(1)).map_err(anyhow::Error::msg)?;
            pb.finish_and_clear();
            let (hi, lo) = (study.wide_top_hz, study.low_passed_top_hz);
            crate::say!(
                "| r/a | precision, band to {hi:.0} Hz | recall | precision, low-passed to {lo:.0} Hz | recall |\n|---|---|---|---|---|"
            );
            for r in &study.rows {
                let (w, f) = (&r.wide, &r.low_passed);
                crate::say!(
                    "| {:.2} | {:.3} | {:.3} | {:.3} | {:.3} |",
                    r.radius_ratio,
                    w.precision(),
                    w.recall(),
                    f.precision(),
                    f.recall()
                );
            }
            write_bytes_atomic(&a.out.join("sensor_position.csv"), study.csv().as_bytes())?;
            crate::plot::study::sensor_position(&study, &a.out)?;
            crate::plot::study::envelopes(&study, &a.out.join("sensor_position_envelopes.png"))?;
            crate::say!("wrote {}/sensor_position.csv, .svg, .png and sensor_position_envelopes.png", a.out.display());
        }
    }
    Ok(())
}
