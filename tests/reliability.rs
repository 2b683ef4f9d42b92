//! Reliability, as a hostile or careless user would probe it: a closed output pipe, settings
//! that imply absurd work, pathological inputs, and datasets that must be neither destroyed
//! nor mixed (a foreign folder, two writers, a killed run, outputs aimed at a dataset's
//! files).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("echopipe-reliability-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn cmd(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_echopipe"));
    c.current_dir(env!("CARGO_MANIFEST_DIR")).env("RAYON_NUM_THREADS", "2").args(args);
    c
}

fn run(args: &[&str]) -> Output {
    cmd(args).output().unwrap()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "failed: {}\n{}", String::from_utf8_lossy(&o.stderr), String::from_utf8_lossy(&o.stdout));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn err(o: &Output) -> String {
    assert!(!o.status.success(), "should have failed: {}", String::from_utf8_lossy(&o.stdout));
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn lab_survey(dir: &Path, extra: &[&str]) {
    let mut args = vec!["simulate", "networks/lab.toml", "--out"];
    let d = s(dir);
    args.push(&d);
    args.extend_from_slice(extra);
    ok(&run(&args));
}

/// Every command, its stdout a pipe whose reading end is already closed: it ends quietly
/// with the status of a process killed by SIGPIPE (141), never with a panic.
#[test]
fn every_subcommand_survives_a_closed_stdout() {
    let d = tmp("pipe");
    let data = d.join("data");
    lab_survey(&data, &["--seed", "4"]);
    ok(&run(&["detect", &s(&data)]));
    let generated = d.join("gen.toml");
    let bench = d.join("bench");
    let shard = |k: &str| -> Vec<String> {
        ["bench", "networks/lab.toml", "--seeds", "2", "--priors", "x0", "--shard", &format!("{k}/2"), "--out"]
            .iter()
            .map(|x| x.to_string())
            .chain([s(&bench.join(k))])
            .collect()
    };
    let cases: Vec<Vec<String>> = vec![
        vec!["--help".into()],
        vec!["--version".into()],
        vec!["network".into(), "networks/street.toml".into()],
        vec!["ir".into(), "networks/lab.toml".into(), "--at".into(), "5".into(), "--out".into(), s(&d.join("ir"))],
        vec!["simulate".into(), "networks/lab.toml".into(), "--out".into(), s(&d.join("sim"))],
        vec!["detect".into(), s(&data), "--out".into(), s(&d.join("echoes.json"))],
        vec!["plot-ir".into(), s(&data), "--out".into(), s(&d.join("stack"))],
        vec!["localize".into(), s(&data), "--echoes".into(), s(&data.join("echoes.json")), "--out".into(), s(&d.join("loc"))],
        vec!["generate".into(), "--family".into(), "main".into(), "--out".into(), s(&generated)],
        vec!["sweep".into(), "--figure".into(), "7a".into(), "--trials".into(), "1".into(), "--out".into(), s(&d.join("sweep"))],
        shard("1"),
        shard("2"),
        vec!["merge".into(), s(&bench.join("1")), s(&bench.join("2")), "--out".into(), s(&d.join("merged"))],
        vec!["compare".into(), s(&bench.join("1")), s(&bench.join("1")), "--resamples".into(), "100".into()],
        vec!["study".into(), "sensor-position".into(), "--out".into(), s(&d.join("study"))],
        vec!["demo".into(), "--out".into(), s(&d.join("demo"))],
    ];
    for args in &cases {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = cmd(&a).stdout(writer).stderr(Stdio::piped()).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!e.contains("panicked"), "{a:?}: {e}");
        assert_eq!(o.status.code(), Some(141), "{a:?}: {:?}\n{e}", o.status);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// Settings that imply absurd work are refused at once, naming the file, the field, the size
/// and the limit (each of these once aborted the process or ran for minutes).
#[test]
fn absurd_settings_are_refused_before_the_work_starts() {
    let d = tmp("limits");
    let lab = std::fs::read_to_string("networks/lab.toml").unwrap();
    let layout = |name: &str, from: &str, to: &str| -> String {
        assert!(lab.contains(from), "{from}");
        let p = d.join(name);
        std::fs::write(&p, lab.replacen(from, to, 1)).unwrap();
        s(&p)
    };
    let survey = |name: &str, body: &str| -> String {
        let p = d.join(name);
        std::fs::write(&p, format!("[survey]\n{body}\n")).unwrap();
        s(&p)
    };
    let out = s(&d.join("out"));
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec!["simulate".into(), "networks/lab.toml".into(), "--survey".into(), survey("hum.toml", "hum_harmonics = 4000000000")],
            vec!["hum.toml", "hum_harmonics", "at most 100"],
        ),
        (vec!["ir".into(), "networks/lab.toml".into(), "--at".into(), "-1".into()], vec!["position -1 m", "off the route", "27.6"]),
        (
            vec!["simulate".into(), "networks/lab.toml".into(), "--labels".into(), "everything".into()],
            vec!["--labels", "everything", "compact", "full"],
        ),
        (
            vec!["simulate".into(), "networks/lab.toml".into(), "--max-label-bytes".into(), "1000".into()],
            vec!["max_label_bytes = 1000", "truth.json"],
        ),
        (
            vec![
                "simulate".into(),
                "networks/lab.toml".into(),
                "--survey".into(),
                survey("high_hum.toml", "hum_hz = 1000\nhum_harmonics = 50"),
            ],
            vec!["high_hum.toml", "hum_harmonics", "Nyquist"],
        ),
        (
            vec!["simulate".into(), "networks/lab.toml".into(), "--survey".into(), survey("rec.toml", "recording_s = 1e6")],
            vec!["rec.toml", "recording_s", "16000000000 samples", "limit of 4194304"],
        ),
        (
            vec![
                "simulate".into(),
                "networks/lab.toml".into(),
                "--survey".into(),
                survey("step.toml", "step_m = 0.001\nstep_jitter_m = 0.0"),
            ],
            vec!["step.toml", "step_m", "26602 recordings", "--max-recordings"],
        ),
        (
            vec!["simulate".into(), "networks/lab.toml".into(), "--survey".into(), survey("snr.toml", "snr_db = -1e308")],
            vec!["snr.toml", "snr_db", "-1e308"],
        ),
        (
            vec!["simulate".into(), "networks/lab.toml".into(), "--survey".into(), survey("dc.toml", "direct_coupling = 1e300")],
            vec!["dc.toml", "direct_coupling"],
        ),
        (
            vec!["simulate".into(), "networks/lab.toml".into(), "--measurements-only".into(), "--theta-fp".into(), "1000000000".into()],
            vec!["--theta-fp", "limit of 1000"],
        ),
        (
            vec!["simulate".into(), layout("long.toml", "length_m = 21.6", "length_m = 1e300")],
            vec!["long.toml", "main_a", "length_m", "max_pipe_length_m"],
        ),
        (
            vec!["ir".into(), layout("wide.toml", "diameter_m = 0.15", "diameter_m = 1e300"), "--at".into(), "5".into()],
            vec!["wide.toml", "main_a", "diameter_m", "wider than any pipe"],
        ),
        (
            vec!["ir".into(), layout("joints.toml", "joint_spacing_m = 3.6", "joint_spacing_m = 0.00005"), "--at".into(), "5".into()],
            vec!["joints.toml", "joint_spacing_m", "431999 joints", "max_joints_per_pipe"],
        ),
        (
            vec![
                "ir".into(),
                layout("order.toml", "[route]", "[synthesis]\nmax_order = 50\namplitude_floor = 1e-300\n\n[route]"),
                "--at".into(),
                "5".into(),
            ],
            vec!["order.toml", "amplitude_floor", "max_paths"],
        ),
        (
            vec!["network".into(), layout("zero.toml", "kind = \"closed_end\"", "kind = \"closed_end\"\nreflection = \"/dev/zero\"")],
            vec!["zero.toml", "L1", "reflection", "not a regular file"],
        ),
    ];
    for (args, words) in cases {
        let mut a: Vec<&str> = args.iter().map(String::as_str).collect();
        a.extend(["--out", &out]);
        if a[0] == "network" {
            a.truncate(2);
        }
        let started = Instant::now();
        let e = err(&run(&a));
        assert!(started.elapsed() < Duration::from_secs(20), "{a:?} took {:?}", started.elapsed());
        for w in words {
            assert!(e.contains(w), "{a:?}: `{w}` missing from: {e}");
        }
    }
    assert!(!d.join("out").exists(), "a refused run left an output folder");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Inputs that once hung or exhausted memory: a FIFO in place of a recording, thousands of
/// copies of one echo distance, odometry steps in the wrong unit, a long manhole chain with no
/// route, a survey whose declared route is 10 000 km.
#[test]
fn pathological_inputs_end_in_bounded_time() {
    let d = tmp("patho");
    let data = d.join("data");
    lab_survey(&data, &["--seed", "2"]);
    ok(&run(&["detect", &s(&data)]));
    let manifest = std::fs::read_to_string(data.join("survey.toml")).unwrap();
    let timed = |args: &[&str]| -> (Output, Duration) {
        let started = Instant::now();
        let o = run(args);
        (o, started.elapsed())
    };
    // A FIFO is refused, not read forever.
    let fifo = d.join("fifo");
    std::fs::create_dir_all(&fifo).unwrap();
    for e in std::fs::read_dir(&data).unwrap().flatten() {
        if e.path().is_file() && e.file_name() != "echoes.json" {
            std::fs::copy(e.path(), fifo.join(e.file_name())).unwrap();
        }
    }
    std::fs::remove_file(fifo.join("rec_0003.wav")).unwrap();
    assert!(Command::new("mkfifo").arg(fifo.join("rec_0003.wav")).status().unwrap().success());
    let (o, t) = timed(&["detect", &s(&fifo)]);
    let e = err(&o);
    assert!(e.contains("rec_0003.wav") && e.contains("not a regular file"), "{e}");
    assert!(t < Duration::from_secs(20));
    // Five thousand copies of one distance: merged on read, the result that of one copy.
    let echoes: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(data.join("echoes.json")).unwrap()).unwrap();
    let mut copies = echoes.clone();
    let first = copies["recordings"][3]["distances_m"][0].as_f64().unwrap();
    let amp = copies["recordings"][3]["amplitudes"][0].as_f64().unwrap();
    copies["recordings"][3]["distances_m"] = serde_json::json!(vec![first; 5000]);
    copies["recordings"][3]["amplitudes"] = serde_json::json!(vec![amp; 5000]);
    let mut one = echoes.clone();
    one["recordings"][3]["distances_m"] = serde_json::json!([first]);
    one["recordings"][3]["amplitudes"] = serde_json::json!([amp]);
    // Unsorted distances give the result of sorted ones.
    let mut shuffled = one.clone();
    for key in ["distances_m", "amplitudes"] {
        shuffled["recordings"][5][key].as_array_mut().unwrap().reverse();
    }
    let mut results = Vec::new();
    for (name, doc) in [("copies", &copies), ("one", &one), ("shuffled", &shuffled)] {
        let file = d.join(format!("{name}.json"));
        std::fs::write(&file, doc.to_string()).unwrap();
        let out = d.join(format!("loc-{name}"));
        let (o, t) = timed(&["localize", &s(&data), "--echoes", &s(&file), "--algorithm", "advanced", "--out", &s(&out)]);
        ok(&o);
        assert!(t < Duration::from_secs(20), "{name}: {t:?}");
        let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
        results.push(r["poses"].clone());
    }
    assert_eq!(results[0], results[1], "5000 copies of an echo differ from one");
    // An odometry step in the wrong unit, and a 10 000 km route, are refused naming the field.
    for (from_to, field) in [
        (("odometry_m = 0.0", "odometry_m = 1e20"), "recordings[0].odometry_m"),
        (("route_length_m = 27.6", "route_length_m = 1e7"), "route_length_m"),
        (("sigma_u_m = 0.5", "sigma_u_m = 1e300"), "sigma_u_m"),
    ] {
        assert!(manifest.contains(from_to.0), "{}", from_to.0);
        std::fs::write(data.join("survey.toml"), manifest.replacen(from_to.0, from_to.1, 1)).unwrap();
        for args in [vec!["detect", "--out"], vec!["localize", "--out"]] {
            let out = s(&d.join("x"));
            let mut a = args.clone();
            a.insert(1, "placeholder");
            let dir = s(&data);
            a[1] = &dir;
            a.push(&out);
            let e = err(&run(&a));
            assert!(e.contains("survey.toml") && e.contains(field), "{a:?}: {e}");
        }
    }
    std::fs::write(data.join("survey.toml"), &manifest).unwrap();
    // A chain of a thousand manholes with no [route]: the default route in well under a second
    // per hundred manholes (it took 81 s).
    let mut chain = String::new();
    for i in 0..1000 {
        chain += &format!("[[nodes]]\nid = \"M{i}\"\nkind = \"manhole\"\nposition = [{}.0, 0.0]\n", i * 10);
    }
    for i in 0..999 {
        chain += &format!("[[pipes]]\nid = \"p{i}\"\nfrom = \"M{i}\"\nto = \"M{}\"\nlength_m = 10.0\n", i + 1);
    }
    std::fs::write(d.join("chain.toml"), chain).unwrap();
    let (o, t) = timed(&["network", &s(&d.join("chain.toml"))]);
    assert!(ok(&o).contains("route M0..M999 (9990.00 m)"));
    assert!(t < Duration::from_secs(20), "{t:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// A folder of someone else's files is refused without --force, and with it nothing of theirs
/// is deleted; the output of other commands is never written over a dataset's files.
#[test]
fn datasets_are_neither_destroyed_nor_mixed() {
    let d = tmp("mix");
    let foreign = d.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("rec_0001.wav"), "theirs").unwrap();
    std::fs::write(foreign.join("rec_0099.wav"), "theirs").unwrap();
    let e = err(&run(&["simulate", "networks/lab.toml", "--out", &s(&foreign)]));
    assert!(e.contains("not empty") && e.contains("rec_0001.wav") && e.contains("--force"), "{e}");
    assert_eq!(std::fs::read_to_string(foreign.join("rec_0001.wav")).unwrap(), "theirs");
    assert!(!foreign.join(".echopipe.lock").exists(), "a refusal left a lock");
    ok(&run(&["simulate", "networks/lab.toml", "--out", &s(&foreign), "--force"]));
    assert_eq!(std::fs::read_to_string(foreign.join("rec_0099.wav")).unwrap(), "theirs", "a foreign file was deleted");
    // A dataset is not replaced without --force; with it, a shorter survey removes the old
    // dataset's extra recordings (they were its own) and keeps the foreign file.
    let e = err(&run(&["simulate", "networks/lab.toml", "--out", &s(&foreign)]));
    assert!(e.contains("already holds a dataset"), "{e}");
    let short = d.join("short.toml");
    std::fs::write(&short, "[survey]\nstep_m = 6.0\n").unwrap();
    ok(&run(&["simulate", "networks/lab.toml", "--survey", &s(&short), "--out", &s(&foreign), "--force"]));
    let wavs: Vec<String> = std::fs::read_dir(&foreign)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("rec_"))
        .collect();
    assert!(wavs.contains(&"rec_0099.wav".to_string()) && wavs.len() <= 7, "{wavs:?}");
    // Outputs aimed at a dataset's files or into a dataset are refused without --force.
    let data = d.join("data");
    lab_survey(&data, &[]);
    let before = std::fs::read(data.join("survey.toml")).unwrap();
    for args in [
        vec!["detect".to_string(), s(&data), "--out".into(), s(&data.join("survey.toml"))],
        vec!["network".into(), "networks/lab.toml".into(), "--svg".into(), s(&data.join("survey.toml"))],
        vec!["network".into(), "networks/lab.toml".into(), "--svg".into(), s(&data.join("rec_0002.wav"))],
        vec!["localize".into(), s(&data), "--out".into(), s(&foreign)],
        vec!["ir".into(), "networks/lab.toml".into(), "--at".into(), "3".into(), "--out".into(), s(&data)],
        vec!["generate".into(), "--family".into(), "main".into(), "--out".into(), s(&data.join("truth.json"))],
    ] {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let e = err(&run(&a));
        assert!(e.contains("dataset") && e.contains("--force"), "{a:?}: {e}");
    }
    assert_eq!(std::fs::read(data.join("survey.toml")).unwrap(), before);
    // A measurement-level dataset's echoes.json is its data: detect does not overwrite it.
    let m = d.join("measured");
    ok(&run(&["simulate", "networks/lab.toml", "--measurements-only", "--out", &s(&m)]));
    let e = err(&run(&["detect", &s(&data), "--out", &s(&m.join("echoes.json"))]));
    assert!(e.contains("echoes.json") && e.contains("--force"), "{e}");
    // A truth of another survey is an error, not a score over the shorter list.
    std::fs::copy(foreign.join("truth.json"), data.join("truth.json")).unwrap();
    let e = err(&run(&["detect", &s(&data), "--score", "--out", &s(&d.join("e.json"))]));
    assert!(e.contains("truth.json") && e.contains("another survey"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Two writers of one folder: the second refuses, naming the first's process. A run killed
/// part-way over an old dataset never leaves a folder that looks complete: either no
/// survey.toml, or a whole, consistent dataset. The next run cleans the dead run's temporary
/// files.
#[test]
fn concurrent_and_killed_runs_leave_no_mixed_dataset() {
    let d = tmp("kill");
    let data = d.join("data");
    let long = d.join("long.toml");
    // Long enough to be caught while running: ~200 recordings with impulse responses.
    std::fs::write(&long, "[survey]\nstep_m = 0.6\nstep_jitter_m = 0.05\n").unwrap();
    let slow = |extra: &[&str]| {
        let mut a = vec!["simulate", "networks/long_pipe.toml", "--write-ir", "--out"];
        let ds = s(&data);
        let ls = s(&long);
        a.push(&ds);
        a.extend(["--survey", &ls]);
        a.extend_from_slice(extra);
        cmd(&a).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap()
    };
    lab_survey(&data, &[]);
    let first = slow(&["--force"]);
    let pid = first.id();
    // Wait for the lock, then start a second writer.
    let started = Instant::now();
    while !data.join(".echopipe.lock").exists() && started.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let e = err(&run(&["simulate", "networks/lab.toml", "--out", &s(&data), "--force"]));
    assert!(e.contains(&format!("process {pid}")), "{e}");
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Kill runs at several moments and inspect what they leave.
    for delay_ms in [30, 120, 300, 600, 900] {
        let mut child = slow(&["--force"]);
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill();
        let _ = child.wait();
        let manifest = data.join("survey.toml");
        if manifest.exists() {
            let survey = localize::dataset::survey::Survey::from_file(&manifest).unwrap();
            let truth = localize::dataset::truth::Truth::from_file_for(&data.join("truth.json"), &survey).unwrap();
            assert_eq!(truth.poses.len(), survey.recordings.len());
            for r in &survey.recordings {
                localize::files::read_wav(&data.join(&r.file)).unwrap();
            }
        } else {
            let e = err(&run(&["detect", &s(&data), "--out", &s(&d.join("e.json"))]));
            assert!(e.contains("survey.toml"), "{e}");
        }
        // The next run needs --force (the folder holds an old or partial dataset), removes the
        // dead run's temporaries, and leaves a complete dataset.
        let e = err(&run(&["simulate", "networks/lab.toml", "--out", &s(&data)]));
        assert!(e.contains("dataset"), "{e}");
        lab_survey(&data, &["--force"]);
        let left: Vec<String> = std::fs::read_dir(&data)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".tmp") || n == ".echopipe.lock")
            .collect();
        assert!(left.is_empty(), "after a kill at {delay_ms} ms: {left:?}");
        ok(&run(&["detect", &s(&data), "--score", "--out", &s(&d.join("e.json"))]));
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// A missing file is named once with its cause once (not `path: cause: cause`).
#[test]
fn an_os_error_is_reported_once_with_its_path() {
    let d = tmp("oserror");
    let missing = d.join("nowhere");
    let e = err(&run(&["detect", &s(&missing)]));
    assert!(e.contains("nowhere/survey.toml"), "{e}");
    assert_eq!(e.matches("No such file or directory").count(), 1, "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The lab layout's text.
fn sim_text() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/networks/lab.toml")).unwrap()
}

/// The shipped layouts are built in: the demo and a sweep run from an empty folder, and a
/// layout is addressed by name (`network --list` names them; an unknown name lists them).
#[test]
fn the_shipped_layouts_work_from_any_directory() {
    let d = tmp("anywhere");
    std::fs::create_dir_all(&d).unwrap();
    let here = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_echopipe")).current_dir(&d).args(args).output().unwrap();
    ok(&here(&["demo"]));
    assert!(d.join("out/demo/survey/survey.toml").is_file());
    // Every picture in both formats.
    for stem in ["network", "ir", "ir_stack", "localize_echo-slam/trajectory", "localize_echo-slam/map", "localize_advanced/map"] {
        let png = std::fs::read(d.join(format!("out/demo/{stem}.png"))).unwrap_or_default();
        assert!(png.starts_with(b"\x89PNG"), "{stem}.png");
        let svg = std::fs::read_to_string(d.join(format!("out/demo/{stem}.svg"))).unwrap_or_default();
        assert!(svg.contains("<svg"), "{stem}.svg");
    }
    ok(&here(&["sweep", "--figure", "7a", "--trials", "2", "--out", "sw"]));
    let list = here(&["network", "--list"]);
    ok(&list);
    let text = String::from_utf8_lossy(&list.stdout);
    for name in ["lab", "long_pipe", "paper_example", "street"] {
        assert!(text.lines().any(|l| l.starts_with(name)), "{text}");
    }
    ok(&here(&["network", "street"]));
    // An output's missing folders are created.
    ok(&here(&["network", "street", "--svg", "deep/er/plan.svg"]));
    assert!(d.join("deep/er/plan.svg").is_file());
    // A position exactly on a node is refused, naming the node and offering both sides; a
    // negative one is read as a number and refused as off the route.
    let e = err(&here(&["ir", "lab", "--at", "21.6", "--out", "ir"]));
    assert!(e.contains("`J1`") && e.contains("--at 21.599") && e.contains("--at 21.601"), "{e}");
    let e = err(&here(&["ir", "lab", "--at", "-1", "--out", "ir"]));
    assert!(e.contains("-1") && !e.contains("unexpected argument"), "{e}");
    // A value in the wrong unit is warned about, naming the file and the field.
    std::fs::write(d.join("wide.toml"), sim_text().replacen("diameter_m = 0.15", "diameter_m = 15.0", 1)).unwrap();
    let o = here(&["network", "wide.toml"]);
    ok(&o);
    let warn = String::from_utf8_lossy(&o.stderr);
    assert!(warn.contains("warning: wide.toml") && warn.contains("diameter_m"), "{warn}");
    let e = err(&here(&["network", "nosuch"]));
    assert!(e.contains("nosuch") && e.contains("lab, long_pipe, paper_example, street"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// The measurement-level simulator takes σz from the survey settings, as it takes σu, unless
/// `--sigma-z` is given: the command line retypes no library default.
#[test]
fn measurement_level_defaults_come_from_the_survey() {
    let d = tmp("sigmaz");
    std::fs::write(d.join("s.toml"), "[survey]\nsigma_z_m = 0.23\nsigma_u_m = 0.37\n").unwrap();
    let read = |dir: &Path| std::fs::read_to_string(dir.join("survey.toml")).unwrap();
    let a = d.join("a");
    ok(&run(&["simulate", "lab", "--measurements-only", "--survey", &s(&d.join("s.toml")), "--out", &s(&a)]));
    let text = read(&a);
    assert!(text.contains("sigma_z_m = 0.23") && text.contains("sigma_u_m = 0.37"), "{text}");
    let b = d.join("b");
    ok(&run(&["simulate", "lab", "--measurements-only", "--survey", &s(&d.join("s.toml")), "--sigma-z", "0.05", "--out", &s(&b)]));
    assert!(read(&b).contains("sigma_z_m = 0.05"));
    std::fs::remove_dir_all(&d).unwrap();
}
