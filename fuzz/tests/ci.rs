//! The fuzzer's short deterministic pass, run by CI: a few hundred inputs per target, none of
//! which may panic; and the seed corpus itself is valid input (so mutations start from
//! something the readers accept).

use fuzz::targets::{Corpus, Target};
use fuzz::{Budget, Settings};
use std::path::Path;
use std::time::Duration;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn the_seed_corpus_is_accepted_by_its_readers() {
    let c = Corpus::load(root()).unwrap();
    assert!(c.layouts.len() >= 8 && c.surveys.len() >= 3 && c.wavs.len() >= 3);
    for (text, dir) in &c.layouts {
        sim::scenario::Scenario::from_toml(text, "corpus", dir).unwrap();
    }
    let survey: localize::dataset::survey::Survey = toml::from_str(&c.survey_toml).unwrap();
    survey.check().unwrap();
    let d = root().join("fuzz/corpus/dataset");
    localize::dataset::echoes::Echoes::from_file(&d.join("echoes.json")).unwrap();
    localize::dataset::truth::Truth::from_file_for(&d.join("truth.json"), &survey).unwrap();
    for e in std::fs::read_dir(root().join("fuzz/corpus/wav")).unwrap().flatten() {
        localize::files::read_wav(&e.path()).unwrap();
    }
}

/// 300 inputs per target (about 10 s on two cores): no panic, and every target both accepts
/// and refuses some of its inputs (the mutations reach past the parsers).
#[test]
fn a_short_deterministic_pass_finds_nothing() {
    let s = Settings {
        seed: 20261213,
        targets: Target::ALL.to_vec(),
        budget: Budget::Inputs(300),
        slow: Duration::from_secs(3600),
        findings_dir: None,
        trace: false,
    };
    let report = fuzz::run(root(), &s, &|_, _| {}).unwrap();
    assert!(report.findings.is_empty(), "{:#?}", report.findings);
    for (t, c) in &report.counts {
        assert_eq!(c.inputs, 300, "{}", t.name());
        assert!(c.accepted > 0 && c.refused > 0, "{}: {c:?}", t.name());
    }
    // The same seed gives the same inputs, so the same counts.
    let again = fuzz::run(
        root(),
        &Settings { targets: vec![Target::Layout, Target::Localizer], budget: Budget::Inputs(50), ..s.clone() },
        &|_, _| {},
    )
    .unwrap();
    let first = fuzz::run(
        root(),
        &Settings { targets: vec![Target::Localizer, Target::Layout], budget: Budget::Inputs(50), ..s.clone() },
        &|_, _| {},
    )
    .unwrap();
    let by = |r: &fuzz::Report, t: Target| r.counts.iter().find(|c| c.0 == t).map(|c| c.1.clone());
    for t in [Target::Layout, Target::Localizer] {
        assert_eq!(by(&again, t), by(&first, t), "{}", t.name());
    }
}
