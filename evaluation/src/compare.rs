//! Two benchmark runs of the same surveys compared survey by survey: did a change to the
//! localizer (or to its settings) help, and is the help larger than the luck of the draw?
//!
//! A family's mean error rate over 60–80 surveys moves by a few hundredths from one set of
//! seeds to the next, so a change that lowers it by 0.02 on one set may raise it on another.
//! Pairing removes most of that: both runs localized the very same recordings, so the
//! difference of their error rates, survey by survey, carries only the change's effect and the
//! surveys it happened to flip. Its mean over a block of surveys is the change's effect there,
//! and a bootstrap over the block's surveys (resampling the paired differences with
//! replacement, `resamples` times, the 2.5 % and 97.5 % quantiles of the resampled means: the
//! percentile interval) says how sure that mean is. The interval assumes the surveys of a block
//! are independent draws of its setting, as the benchmark's seeds make them.

use crate::bench::BenchRow;
use crate::table::{mean, quantile};
use rand::{RngExt, SeedableRng};
use std::collections::BTreeMap;

/// Most bootstrap resamples a comparison takes (each costs one pass over a block).
pub const MAX_RESAMPLES: usize = 1_000_000;

/// Most random draws a comparison makes (resamples × surveys, each survey in its block and in
/// the pooled one): some 10 s on one core.
pub const MAX_DRAWS: u64 = 2_000_000_000;

/// One block of paired surveys: a family, priors, σu and algorithm, or all families pooled.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CompareRow {
    /// Layout family, or `all` for every family pooled.
    pub family: String,
    /// `x0` or `ends`.
    pub priors: String,
    /// Odometry noise σu, m; `None` in a pooled row (every σu).
    pub sigma_u_m: Option<f64>,
    /// Algorithm name.
    pub algorithm: String,
    /// Surveys in both runs with an error rate.
    pub surveys: usize,
    /// Mean error rate of the baseline run over those surveys.
    pub baseline: f64,
    /// Mean error rate of the candidate run over the same surveys.
    pub candidate: f64,
    /// candidate − baseline (negative: the candidate is better).
    pub difference: f64,
    /// Lower end of the 95 % bootstrap interval of the difference.
    pub low: f64,
    /// Upper end of the 95 % bootstrap interval of the difference.
    pub high: f64,
    /// Surveys whose error rate the candidate lowered.
    pub better: usize,
    /// Surveys whose error rate the candidate raised.
    pub worse: usize,
}

impl CompareRow {
    /// `same` when no survey changed, `better` or `worse` when the interval excludes 0, else
    /// `not resolved`.
    pub fn verdict(&self) -> &'static str {
        if self.better == 0 && self.worse == 0 {
            "same"
        } else if self.high < 0.0 {
            "better"
        } else if self.low > 0.0 {
            "worse"
        } else {
            "not resolved"
        }
    }
}

/// What identifies a survey's row in both runs (floats by their bits: the same CSV text
/// parses to the same bits).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Survey {
    layout: String,
    family: String,
    seed: u64,
    sigma_u: u64,
    snr: Option<u64>,
    priors: String,
    algorithm: String,
}

impl Survey {
    fn of(r: &BenchRow) -> Self {
        Survey {
            layout: r.layout.clone(),
            family: r.family.clone(),
            seed: r.seed,
            sigma_u: r.sigma_u_m.to_bits(),
            snr: r.snr_db.map(f64::to_bits),
            priors: r.priors.clone(),
            algorithm: r.algorithm.clone(),
        }
    }
}

/// A block of surveys compared together: σu `None` (and family `all`) pools every one.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Block {
    family: String,
    priors: String,
    sigma_u: Option<u64>,
    algorithm: String,
}

/// The rows of `rows` (named `name` in errors) with an error rate, by survey; an error when
/// one survey appears twice (two runs concatenated, or a table that is not a bench.csv).
fn by_survey<'a>(rows: &'a [BenchRow], name: &str) -> Result<BTreeMap<Survey, &'a BenchRow>, String> {
    let mut out = BTreeMap::new();
    for (i, r) in rows.iter().enumerate().filter(|(_, r)| r.error_rate.is_some()) {
        if out.insert(Survey::of(r), r).is_some() {
            return Err(format!(
                "{name}: row {} repeats layout {} seed {} σu {} priors {} algorithm {} (one run's bench.csv expected)",
                i + 1,
                r.layout,
                r.seed,
                r.sigma_u_m,
                r.priors,
                r.algorithm
            ));
        }
    }
    Ok(out)
}

/// The paired comparison of `candidate` against `baseline` (their names go in errors): a row
/// per family, priors, σu and algorithm with surveys in both, then one per priors and algorithm
/// over every family and σu (`all`), each with a 95 % bootstrap interval from `resamples`
/// resamples seeded by `seed` (the same numbers whatever the thread count). Also the count of
/// surveys with an error rate in only one of the two.
pub fn compare(
    baseline: (&[BenchRow], &str),
    candidate: (&[BenchRow], &str),
    resamples: usize,
    seed: u64,
) -> Result<(Vec<CompareRow>, usize), String> {
    if resamples == 0 || resamples > MAX_RESAMPLES {
        return Err(format!("resamples: {resamples} is not between 1 and {MAX_RESAMPLES}"));
    }
    let (a, b) = (by_survey(baseline.0, baseline.1)?, by_survey(candidate.0, candidate.1)?);
    let unpaired = a.keys().filter(|k| !b.contains_key(*k)).count() + b.keys().filter(|k| !a.contains_key(*k)).count();
    // Per block, the paired (baseline, candidate) error rates.
    let mut blocks: BTreeMap<Block, Vec<(f64, f64)>> = BTreeMap::new();
    for (k, ra) in &a {
        let Some(rb) = b.get(k) else { continue };
        let pair = (ra.error_rate.unwrap_or_default(), rb.error_rate.unwrap_or_default());
        let block =
            |family: &str, sigma_u| Block { family: family.into(), priors: k.priors.clone(), sigma_u, algorithm: k.algorithm.clone() };
        blocks.entry(block(&k.family, Some(k.sigma_u))).or_default().push(pair);
        blocks.entry(block("all", None)).or_default().push(pair);
    }
    let draws = resamples as u64 * blocks.values().map(|p| p.len() as u64).sum::<u64>();
    if draws > MAX_DRAWS {
        let paired = a.keys().filter(|k| b.contains_key(*k)).count();
        return Err(format!(
            "resamples: {resamples} over {paired} paired surveys (each in its block and the pooled one) is {draws} draws, more than {MAX_DRAWS}; take fewer"
        ));
    }
    if blocks.is_empty() {
        return Err(format!("{} and {}: no survey has an error rate in both (not runs of the same benchmark?)", baseline.1, candidate.1));
    }
    let mut rows: Vec<CompareRow> = blocks
        .into_iter()
        .enumerate()
        .map(|(i, (Block { family, priors, sigma_u, algorithm }, pairs))| {
            let d: Vec<f64> = pairs.iter().map(|(x, y)| y - x).collect();
            let (low, high) = interval(&d, resamples, seed.wrapping_add(i as u64));
            CompareRow {
                family,
                priors,
                sigma_u_m: sigma_u.map(f64::from_bits),
                algorithm,
                surveys: pairs.len(),
                baseline: mean(&pairs.iter().map(|p| p.0).collect::<Vec<_>>()).unwrap_or_default(),
                candidate: mean(&pairs.iter().map(|p| p.1).collect::<Vec<_>>()).unwrap_or_default(),
                difference: mean(&d).unwrap_or_default(),
                low,
                high,
                better: d.iter().filter(|&&v| v < 0.0).count(),
                worse: d.iter().filter(|&&v| v > 0.0).count(),
            }
        })
        .collect();
    // The pooled rows last, per algorithm and priors.
    rows.sort_by_key(|r| (r.family == "all", r.algorithm.clone(), r.priors.clone()));
    Ok((rows, unpaired))
}

/// The 95 % percentile bootstrap interval of the mean of `d`.
fn interval(d: &[f64], resamples: usize, seed: u64) -> (f64, f64) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = d.len();
    let means: Vec<f64> = (0..resamples).map(|_| (0..n).map(|_| d[rng.random_range(0..n)]).sum::<f64>() / n as f64).collect();
    (quantile(&means, 0.025).unwrap_or_default(), quantile(&means, 0.975).unwrap_or_default())
}

/// The comparison as a Markdown table.
pub fn markdown(rows: &[CompareRow]) -> String {
    let mut s = String::from(
        "| family | priors | σu, m | algorithm | surveys | baseline | candidate | difference | 95 % interval | better / worse | verdict |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let su = r.sigma_u_m.map_or("all".to_string(), |v| format!("{v}"));
        s.push_str(&format!(
            "| {} | {} | {su} | {} | {} | {:.3} | {:.3} | {:+.3} | [{:+.3}, {:+.3}] | {} / {} | {} |\n",
            r.family,
            r.priors,
            r.algorithm,
            r.surveys,
            r.baseline,
            r.candidate,
            r.difference,
            r.low,
            r.high,
            r.better,
            r.worse,
            r.verdict()
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(family: &str, seed: u64, error_rate: f64) -> BenchRow {
        BenchRow {
            layout: format!("{family}-1"),
            family: family.into(),
            seed,
            sigma_u_m: 0.5,
            snr_db: Some(20.0),
            priors: "x0".into(),
            algorithm: "echo-slam".into(),
            error_rate: Some(error_rate),
            ..BenchRow::default()
        }
    }

    #[test]
    fn a_run_against_itself_differs_by_nothing() {
        let a: Vec<BenchRow> = (0..20).map(|s| row("main", s, (s % 4) as f64 * 0.1)).collect();
        let (rows, unpaired) = compare((&a, "a"), (&a, "a"), 500, 1).unwrap();
        assert_eq!((rows.len(), unpaired), (2, 0));
        for r in &rows {
            assert_eq!((r.difference, r.low, r.high, r.better, r.worse, r.surveys), (0.0, 0.0, 0.0, 0, 0, 20));
            assert_eq!(r.verdict(), "same");
        }
    }

    #[test]
    fn a_shift_on_every_survey_is_the_difference_and_its_whole_interval() {
        let a: Vec<BenchRow> = (0..30).map(|s| row("route", s, 0.3 + (s % 3) as f64 * 0.1)).collect();
        let b: Vec<BenchRow> = a.iter().map(|r| BenchRow { error_rate: r.error_rate.map(|v| v - 0.125), ..r.clone() }).collect();
        let (rows, _) = compare((&a, "a"), (&b, "b"), 500, 1).unwrap();
        for r in &rows {
            assert!((r.difference + 0.125).abs() < 1e-12 && (r.low + 0.125).abs() < 1e-12 && (r.high + 0.125).abs() < 1e-12, "{r:?}");
            assert_eq!((r.better, r.worse, r.verdict()), (30, 0, "better"));
            assert!((r.baseline - r.candidate - 0.125).abs() < 1e-12);
        }
    }

    /// Differences of ±0.2 in equal numbers over 400 surveys: mean 0, standard deviation 0.2,
    /// so the mean's standard error is 0.01 and the 95 % interval about ±1.96 × 0.01.
    #[test]
    fn the_interval_has_the_width_the_standard_error_gives() {
        let a: Vec<BenchRow> = (0..400).map(|s| row("defects", s, 0.5)).collect();
        let b: Vec<BenchRow> =
            a.iter().map(|r| BenchRow { error_rate: Some(if r.seed % 2 == 0 { 0.7 } else { 0.3 }), ..r.clone() }).collect();
        let (rows, _) = compare((&a, "a"), (&b, "b"), 4000, 7).unwrap();
        let r = &rows[0];
        assert!(r.difference.abs() < 1e-12, "{r:?}");
        assert!((r.high - 0.0196).abs() < 0.003 && (r.low + 0.0196).abs() < 0.003, "{r:?}");
        assert_eq!((r.better, r.worse, r.verdict()), (200, 200, "not resolved"));
        // Seeded: the same interval again.
        assert_eq!(compare((&a, "a"), (&b, "b"), 4000, 7).unwrap().0, rows);
    }

    #[test]
    fn surveys_in_one_run_only_are_counted_and_left_out() {
        let a: Vec<BenchRow> = (0..10).map(|s| row("main", s, 0.2)).collect();
        let mut b: Vec<BenchRow> = (5..15).map(|s| row("main", s, 0.1)).collect();
        b.push(BenchRow { error_rate: None, error: "layout did not load".into(), ..row("main", 99, 0.0) });
        let (rows, unpaired) = compare((&a, "a"), (&b, "b"), 100, 1).unwrap();
        assert_eq!((rows[0].surveys, unpaired), (5, 10));
        assert!((rows[0].difference + 0.1).abs() < 1e-12);
    }

    #[test]
    fn bad_pairs_of_tables_are_refused_by_name() {
        let a: Vec<BenchRow> = (0..3).map(|s| row("main", s, 0.2)).collect();
        let other: Vec<BenchRow> = (0..3).map(|s| row("lab", s, 0.2)).collect();
        assert!(compare((&a, "a.csv"), (&other, "b.csv"), 100, 1).unwrap_err().contains("a.csv and b.csv: no survey"));
        let twice: Vec<BenchRow> = a.iter().chain(&a).cloned().collect();
        let e = compare((&twice, "twice.csv"), (&a, "a.csv"), 100, 1).unwrap_err();
        assert!(e.contains("twice.csv: row 4 repeats layout main-1 seed 0"), "{e}");
        assert!(compare((&a, "a"), (&a, "a"), 0, 1).unwrap_err().contains("resamples: 0"));
        assert!(compare((&a, "a"), (&a, "a"), MAX_RESAMPLES + 1, 1).is_err());
        let many: Vec<BenchRow> = (0..2000).map(|s| row("main", s, 0.2)).collect();
        let e = compare((&many, "a"), (&many, "a"), MAX_RESAMPLES, 1).unwrap_err();
        assert!(e.contains("over 2000 paired surveys") && e.contains("draws, more than"), "{e}");
    }

    #[test]
    fn the_table_names_each_block_and_its_verdict() {
        let a: Vec<BenchRow> = (0..30).map(|s| row("route", s, 0.4)).collect();
        let b: Vec<BenchRow> = a.iter().map(|r| BenchRow { error_rate: Some(0.5), ..r.clone() }).collect();
        let (rows, _) = compare((&a, "a"), (&b, "b"), 200, 1).unwrap();
        let md = markdown(&rows);
        assert!(md.contains("| route | x0 | 0.5 | echo-slam | 30 | 0.400 | 0.500 | +0.100 | [+0.100, +0.100] | 0 / 30 | worse |"), "{md}");
        assert!(md.contains("| all | x0 | all | echo-slam | 30 |"), "{md}");
    }
}
