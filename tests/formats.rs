//! The tables users load: every CSV's header is the column list of docs/formats.md, in order,
//! and its values are those of the JSON beside it.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("echopipe-formats-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn echopipe(args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_echopipe")).current_dir(env!("CARGO_MANIFEST_DIR")).args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

/// The column names of the `| column | type | meaning |` table under `## NAME` in
/// docs/formats.md.
fn documented_columns(name: &str) -> Vec<String> {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/formats.md")).unwrap();
    let section = doc.split(&format!("## {name}\n")).nth(1).unwrap_or_else(|| panic!("no section ## {name}"));
    let section = section.split("\n## ").next().unwrap();
    section
        .lines()
        .skip_while(|l| !l.starts_with("| column |"))
        .skip(2)
        .take_while(|l| l.starts_with("| `"))
        .map(|l| l.split('`').nth(1).unwrap().to_string())
        .collect()
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(String::from).collect()).collect();
    (header, rows)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn num(s: &str) -> Option<f64> {
    (!s.is_empty()).then(|| s.parse().unwrap())
}

/// Equal to the last bit or so: both files hold the shortest decimal of the same f64, but
/// serde_json reads decimals back to within an ulp, not exactly.
fn same(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => (x - y).abs() <= 4.0 * f64::EPSILON * x.abs().max(y.abs()),
        (x, y) => x == y,
    }
}

#[test]
fn every_table_has_its_documented_columns_and_the_values_of_its_json() {
    let d = tmp("lab");
    let dir = d.display().to_string();
    echopipe(&["simulate", "lab", "--labels", "full", "--out", &dir]);
    echopipe(&["detect", &dir]);
    echopipe(&["localize", &dir, "--algorithm", "echo-slam"]);
    echopipe(&["localize", &dir, "--algorithm", "odometry"]);
    for (file, doc) in [
        ("arrivals.csv", "arrivals.csv"),
        ("echoes.csv", "echoes.csv"),
        ("localize_echo-slam/poses.csv", "poses.csv"),
        ("localize_echo-slam/features.csv", "features.csv"),
        ("localize_odometry/features.csv", "features.csv"),
    ] {
        let (header, _) = read_csv(&d.join(file));
        assert_eq!(header, documented_columns(doc), "{file}");
    }
    // echoes.csv: the echoes of echoes.json, one row each, in order.
    let echoes = json(&d.join("echoes.json"));
    let (_, rows) = read_csv(&d.join("echoes.csv"));
    let mut k = 0;
    for (pose, r) in echoes["recordings"].as_array().unwrap().iter().enumerate() {
        for (echo, (dist, amp)) in r["distances_m"].as_array().unwrap().iter().zip(r["amplitudes"].as_array().unwrap()).enumerate() {
            let row = &rows[k];
            assert_eq!(
                (row[0].parse::<usize>().unwrap(), row[1].as_str(), row[2].parse::<usize>().unwrap()),
                (pose, r["recording"].as_str().unwrap(), echo)
            );
            assert!(same(num(&row[3]), dist.as_f64()) && same(num(&row[4]), amp.as_f64()), "{row:?}");
            k += 1;
        }
    }
    assert_eq!(k, rows.len());
    // poses.csv: result.json's poses, with the truth and the error.
    let result = json(&d.join("localize_echo-slam/result.json"));
    let (_, rows) = read_csv(&d.join("localize_echo-slam/poses.csv"));
    let poses = result["poses"].as_array().unwrap();
    assert_eq!(rows.len(), poses.len());
    for (t, (row, p)) in rows.iter().zip(poses).enumerate() {
        assert_eq!((row[0].parse::<usize>().unwrap(), row[1].as_str()), (t, p["recording"].as_str().unwrap()));
        for (col, key) in [(3, "x_m"), (4, "sigma_m"), (5, "off_probability"), (6, "true_x_m"), (7, "error_m")] {
            assert!(same(num(&row[col]), p[key].as_f64()), "pose {t} {key}: {row:?}");
        }
        assert!((0.0..=1.0).contains(&p["off_probability"].as_f64().unwrap()), "pose {t}: {p}");
        let section = row[2].parse::<usize>().unwrap();
        assert!(result["sections"][section].as_array().unwrap().iter().any(|x| x.as_u64() == Some(t as u64)), "pose {t}");
    }
    // features.csv: result.json's map; a map-less algorithm gives the header alone.
    let (_, rows) = read_csv(&d.join("localize_echo-slam/features.csv"));
    let features = result["map"]["features"].as_array().unwrap();
    assert!(!rows.is_empty() && rows.len() == features.len());
    for (row, f) in rows.iter().zip(features) {
        assert_eq!(row[0], f["kind"].as_str().unwrap());
        for (col, key) in [(1, "x_m"), (2, "l_m"), (5, "probability")] {
            assert!(same(num(&row[col]), f[key].as_f64()), "{key}: {row:?}");
        }
        assert_eq!(row[6], f["matched"].as_bool().map(|b| b.to_string()).unwrap_or_default());
    }
    assert!(read_csv(&d.join("localize_odometry/features.csv")).1.is_empty());
    std::fs::remove_dir_all(&d).unwrap();
}
