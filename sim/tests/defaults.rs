//! Every public settings `Default` — the simulator's, the front end's and the localizers' — is
//! what its doc comments say: each field documented with "(default X)" has the value X in
//! `Default::default()`.

use localize::sensing::FrontEndSettings;
use sim::acoustics::settings::SynthesisSettings;
use sim::robot::measurements::MeasurementSettings;
use sim::robot::settings::{ChirpSettings, SurveySettings};

/// (field, documented default) of `pub struct NAME` in `src`: the first word after
/// "(default " in a field's doc comment.
fn documented(src: &str, name: &str) -> Vec<(String, String)> {
    let body = src.split(&format!("pub struct {name} {{")).nth(1).unwrap_or_else(|| panic!("no struct {name}"));
    let body = body.split("\n}").next().unwrap();
    let mut doc = String::new();
    let mut out = Vec::new();
    for line in body.lines().map(str::trim) {
        if let Some(d) = line.strip_prefix("///") {
            doc.push_str(d);
            doc.push(' ');
        } else if let Some(field) = line.strip_prefix("pub ").and_then(|l| l.split(':').next()) {
            if let Some(rest) = doc.split("(default ").nth(1) {
                let value: String = rest
                    .chars()
                    .take_while(|c| !matches!(c, ',' | ')' | ';' | ' ' | ':'))
                    .collect::<String>()
                    .trim_end_matches('.')
                    .to_string();
                out.push((field.to_string(), value));
            }
            doc.clear();
        } else if !line.starts_with("#[") {
            doc.clear();
        }
    }
    out
}

/// The value of `field` in a `{:?}` of a flat struct (a tuple whole).
fn debug_value(debug: &str, field: &str) -> String {
    let rest = debug.split(&format!(" {field}: ")).nth(1).unwrap_or_else(|| panic!("no field {field} in {debug}"));
    if rest.starts_with('(') {
        return rest.chars().take_while(|&c| c != ')').collect::<String>() + ")";
    }
    rest.chars().take_while(|c| !matches!(c, ',' | ' ' | '}')).collect()
}

/// The numbers in a text ("400–1200", "(400.0, 1200.0)").
fn numbers(s: &str) -> Vec<f64> {
    s.split(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | 'e'))).filter_map(|t| t.parse().ok()).collect()
}

fn same(doc: &str, value: &str) -> bool {
    let doc = doc.replace('−', "-");
    let doc = doc.as_str();
    // A fraction ("1/3") is its value.
    if let Some((a, b)) = doc.split_once('/')
        && let (Ok(a), Ok(b), Ok(v)) = (a.parse::<f64>(), b.parse::<f64>(), value.parse::<f64>())
    {
        return (a / b - v).abs() < 1e-12;
    }
    let (a, b) = (numbers(doc), numbers(value));
    if !a.is_empty() && !b.is_empty() {
        return a == b;
    }
    doc.eq_ignore_ascii_case(value)
}

fn check(src: &str, name: &str, debug: String, at_least: usize) {
    let fields = documented(src, name);
    assert!(fields.len() >= at_least, "{name}: only {} documented defaults found: {fields:?}", fields.len());
    for (field, doc) in fields {
        let value = debug_value(&debug, &field);
        assert!(same(&doc, &value), "{name}.{field}: documented default {doc}, Default gives {value}");
    }
}

#[test]
fn every_documented_default_is_the_default() {
    let read = |p: &str| std::fs::read_to_string(format!("{}/{p}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let settings = read("src/robot/settings.rs");
    check(&settings, "SurveySettings", format!("{:?}", SurveySettings::default()), 15);
    check(&settings, "ChirpSettings", format!("{:?}", ChirpSettings::default()), 6);
    check(&read("src/acoustics/settings.rs"), "SynthesisSettings", format!("{:?}", SynthesisSettings::default()), 6);
    check(&read("src/robot/measurements.rs"), "MeasurementSettings", format!("{:?}", MeasurementSettings::default()), 9);
    check(&read("../localize/src/sensing.rs"), "FrontEndSettings", format!("{:?}", FrontEndSettings::default()), 10);
}

#[test]
fn every_documented_default_of_the_localizers_is_the_default() {
    use localize::pose_graph::gnc::GncSettings;
    use localize::scoring::ScoreSettings;
    use localize::sections::SectionSettings;
    use localize::slam::PaperSettings;
    use localize::slam::classification::ClassSettings;
    use localize::slam::echo_slam::EchoSlamSettings;
    use localize::slam::relations::RelationSettings;
    let read = |p: &str| std::fs::read_to_string(format!("{}/../localize/src/{p}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    check(&read("slam/echo_slam/mod.rs"), "EchoSlamSettings", format!("{:?}", EchoSlamSettings::default()), 28);
    check(&read("slam/mod.rs"), "PaperSettings", format!("{:?}", PaperSettings::default()), 2);
    check(&read("pose_graph/gnc.rs"), "GncSettings", format!("{:?}", GncSettings::default()), 3);
    check(&read("sections/mod.rs"), "SectionSettings", format!("{:?}", SectionSettings::default()), 4);
    check(&read("slam/classification.rs"), "ClassSettings", format!("{:?}", ClassSettings::default()), 4);
    check(&read("scoring.rs"), "ScoreSettings", format!("{:?}", ScoreSettings::default()), 4);
    check(&read("slam/relations.rs"), "RelationSettings", format!("{:?}", RelationSettings::default()), 4);
}
