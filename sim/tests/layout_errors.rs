//! Bad layouts: every error names the file, the table and the field, and nothing panics.

use sim::acoustics::synthesizer::Synthesizer;
use sim::scenario::Scenario;
use std::path::Path;

const BASE: &str = r#"
[[nodes]]
id = "A"
kind = "manhole"
[[nodes]]
id = "B"
kind = "manhole"
[[pipes]]
id = "p"
from = "A"
to = "B"
length_m = 10.0
"#;

fn error_of(text: &str) -> String {
    Scenario::from_toml(text, "bad.toml", Path::new(".")).expect_err("the layout should be rejected").to_string()
}

fn assert_names(msg: &str, parts: &[&str]) {
    assert!(msg.starts_with("bad.toml"), "no file name in: {msg}");
    for p in parts {
        assert!(msg.contains(p), "`{p}` missing from: {msg}");
    }
}

#[test]
fn the_base_layout_is_valid() {
    let n = Scenario::from_toml(BASE, "bad.toml", Path::new(".")).unwrap();
    assert_eq!(n.network.default_route().unwrap().length_m, 10.0);
}

#[test]
fn unknown_node_referenced() {
    assert_names(&error_of(&BASE.replace("to = \"B\"", "to = \"C\"")), &["pipes.\"p\"", "`to`", "unknown node `C`"]);
}

#[test]
fn duplicate_id() {
    let text = format!("{BASE}\n[[nodes]]\nid = \"A\"\nkind = \"junction\"\n");
    assert_names(&error_of(&text), &["nodes.\"A\"", "`id`", "duplicate id `A`"]);
}

#[test]
fn non_positive_length_and_diameter() {
    assert_names(&error_of(&BASE.replace("length_m = 10.0", "length_m = -3.0")), &["pipes.\"p\"", "`length_m`", "positive", "-3"]);
    assert_names(
        &error_of(&BASE.replace("length_m = 10.0", "length_m = 10.0\ndiameter_m = 0.0")),
        &["pipes.\"p\"", "`diameter_m`", "positive"],
    );
}

#[test]
fn reflection_coefficient_above_one() {
    let text = BASE.replacen("kind = \"manhole\"", "kind = \"manhole\"\nreflection = 1.5", 1);
    assert_names(&error_of(&text), &["nodes.\"A\"", "`reflection`", "[−1, 1]", "1.5"]);
}

#[test]
fn feature_beyond_its_pipe() {
    let text = format!("{BASE}\n[[pipes.features]]\nkind = \"blockage\"\nat_m = 12.0\n");
    assert_names(&error_of(&text), &["pipes.\"p\".features[0]", "`at_m`", "inside its pipe", "10 m long"]);
}

#[test]
fn unknown_feature_and_node_kinds() {
    let text = format!("{BASE}\n[[pipes.features]]\nkind = \"valve\"\nat_m = 2.0\n");
    assert_names(&error_of(&text), &["unknown variant `valve`", "joint", "blockage"]);
    assert_names(&error_of(&BASE.replacen("kind = \"manhole\"", "kind = \"tank\"", 1)), &["unknown variant `tank`", "manhole"]);
}

#[test]
fn malformed_toml_names_the_line() {
    assert_names(&error_of("[[nodes]\nid = 3"), &["line 1"]);
}

#[test]
fn route_that_is_not_connected() {
    let text = format!(
        "{BASE}\n[[nodes]]\nid = \"C\"\nkind = \"manhole\"\n[[nodes]]\nid = \"D\"\nkind = \"closed_end\"\n[[pipes]]\nid = \"q\"\nfrom = \"C\"\nto = \"D\"\nlength_m = 4.0\n[route]\nfrom = \"A\"\nto = \"D\"\n"
    );
    assert_names(&error_of(&text), &["route", "`to`", "not connected"]);
    let text = format!(
        "{BASE}\n[[nodes]]\nid = \"C\"\nkind = \"manhole\"\n[[nodes]]\nid = \"D\"\nkind = \"closed_end\"\n[[pipes]]\nid = \"q\"\nfrom = \"C\"\nto = \"D\"\nlength_m = 4.0\n[route]\npipes = [\"p\", \"q\"]\n"
    );
    assert_names(&error_of(&text), &["route", "`pipes`", "not connected"]);
}

#[test]
fn wrong_degree_and_dangling_nodes() {
    let text = format!("{BASE}\n[[nodes]]\nid = \"E\"\nkind = \"closed_end\"\n");
    assert_names(&error_of(&text), &["nodes.\"E\"", "exactly one pipe", "0 pipe"]);
}

#[test]
fn position_off_the_route() {
    let n = Scenario::from_toml(BASE, "bad.toml", Path::new(".")).unwrap();
    let synth = Synthesizer::new(&n.network, n.network.default_route().unwrap(), n.synthesis.clone());
    for x in [-1.0, 10.5, f64::NAN] {
        let e = synth.impulse_response(x).unwrap_err().to_string();
        assert!(e.contains("off the route") && e.contains("0 to 10"), "{e}");
    }
}

#[test]
fn missing_layout_file_and_table() {
    let e = Scenario::from_file("no/such/layout.toml").unwrap_err().to_string();
    assert!(e.contains("no/such/layout.toml"), "{e}");
    let text = BASE.replacen("kind = \"manhole\"", "kind = \"manhole\"\nreflection = \"missing.csv\"", 1);
    assert_names(&error_of(&text), &["nodes.\"A\"", "`reflection`", "missing.csv"]);
}

#[test]
fn shipped_layouts_are_valid_and_give_the_documented_maps() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../networks");
    let lab = Scenario::from_file(format!("{dir}/lab.toml")).unwrap();
    let m = lab.network.default_route().unwrap().map(&lab.network);
    assert_eq!(m.positions_m(), vec![0.0, 21.6, 27.6]);
    assert_eq!(m.lateral_lengths_m(), vec![0.0, 2.2, 0.0]);
    let ex = Scenario::from_file(format!("{dir}/paper_example.toml")).unwrap();
    let m = ex.network.default_route().unwrap().map(&ex.network);
    assert_eq!(m.positions_m(), vec![0.0, 7.0, 15.0, 25.0]);
    assert_eq!(m.lateral_lengths_m(), vec![0.0, 2.0, 2.0, 0.0]);
    let long = Scenario::from_file(format!("{dir}/long_pipe.toml")).unwrap();
    let m = long.network.default_route().unwrap().map(&long.network);
    assert_eq!(m.route_length_m, 75.0);
    let mut lats: Vec<f64> = m.lateral_lengths_m().into_iter().filter(|&l| l > 0.0).collect();
    assert!(lats.len() >= 4);
    lats.dedup();
    assert!(lats.len() >= 4, "laterals of different lengths");
    let street = Scenario::from_file(format!("{dir}/street.toml")).unwrap();
    assert!(street.network.graph.node_weights().filter(|n| n.kind == sim::network::layout::NodeKind::Manhole).count() >= 3);
}

#[test]
fn shipped_reflection_table_loads_as_an_override() {
    let text = BASE
        .replacen("kind = \"manhole\"", "kind = \"manhole\"\nreflection = \"../assets/reflection/flanged_open_end_150mm.csv\"", 1)
        .replace("length_m = 10.0", "length_m = 10.0\nloss_multiplier = 0.0");
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../networks"));
    let n = Scenario::from_toml(&text, "t.toml", dir).unwrap();
    let synth = Synthesizer::new(&n.network, n.network.default_route().unwrap(), n.synthesis.clone());
    let ir = synth.impulse_response(4.0).unwrap();
    // The table's R at 800 Hz is −0.94 (|R| = e^{−(ka)²}, phase ≈ π − 2k·0.8216a).
    let a = ir.arrivals.iter().find(|a| a.path.len() == 1 && &*a.path[0] == "A").unwrap();
    assert!((a.amplitude.abs() - (-(2.0 * std::f64::consts::PI * 800.0 / 343.0 * 0.075f64).powi(2)).exp()).abs() < 0.02, "{}", a.amplitude);
}

#[test]
fn synthesis_method_and_sensor_position_are_checked() {
    let ok =
        Scenario::from_toml(&format!("[synthesis]\nmethod = \"exact\"\nsensor_radius_ratio = 0.5\n{BASE}"), "bad.toml", Path::new("."))
            .unwrap();
    assert_eq!(ok.synthesis.method, sim::acoustics::settings::SynthesisMethod::Exact);
    assert_eq!(ok.synthesis.sensor_radius_ratio, 0.5);
    let e = error_of(&format!("[synthesis]\nsensor_radius_ratio = 1.2\n{BASE}"));
    assert_names(&e, &["[synthesis]", "`sensor_radius_ratio`", "must lie in [0, 1]"]);
    let e = error_of(&format!("[synthesis]\nmethod = \"fdtd\"\n{BASE}"));
    assert!(e.starts_with("bad.toml") && e.contains("method") && e.contains("paths") && e.contains("exact"), "{e}");
}

/// Values that look like the wrong unit load, with a warning that names the file, the table
/// and the field; plausible values give none.
#[test]
fn implausible_units_are_warned_about() {
    let warnings = |text: &str| Scenario::from_toml(text, "odd.toml", Path::new(".")).unwrap().network.warnings;
    assert!(warnings(BASE).is_empty(), "{:?}", warnings(BASE));
    let wide = warnings(&BASE.replace("length_m = 10.0", "length_m = 10.0\ndiameter_m = 5.0"));
    assert!(
        wide.len() == 1 && wide[0].starts_with("odd.toml") && wide[0].contains("pipes.\"p\"") && wide[0].contains("diameter_m"),
        "{wide:?}"
    );
    let short = warnings(&BASE.replace("length_m = 10.0", "length_m = 0.005"));
    assert!(short.len() == 1 && short[0].contains("length_m") && short[0].contains("0.005"), "{short:?}");
    let fast = warnings(&format!("[medium]\nspeed_of_sound_mps = 1480.0\n{BASE}"));
    assert!(fast.len() == 1 && fast[0].contains("[medium] speed_of_sound_mps") && fast[0].contains("1480"), "{fast:?}");
    let hot = Scenario::from_toml(&format!("[medium]\ntemperature_c = 400.0\n{BASE}"), "odd.toml", Path::new(".")).unwrap_err().to_string();
    assert!(hot.contains("odd.toml") && hot.contains("temperature_c") && hot.contains("100 °C") && hot.contains("400"), "{hot}");
    let wet =
        Scenario::from_toml(&format!("[medium]\nrelative_humidity = 80.0\n{BASE}"), "odd.toml", Path::new(".")).unwrap_err().to_string();
    assert!(wet.contains("relative_humidity") && wet.contains("not a percentage"), "{wet}");
    // Without two manholes the default route runs between pipe ends, and says so.
    let ends = warnings(&BASE.replace("kind = \"manhole\"", "kind = \"closed_end\""));
    assert!(ends.len() == 1 && ends[0].contains("fewer than two manholes") && ends[0].contains("A..B"), "{ends:?}");
}
