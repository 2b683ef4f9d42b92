"""The Python package against the command line: same numbers on the same seed, the same error
messages, documented dtypes and shapes, and every Python example of docs/formats.md running."""

import json
import os
import re
import subprocess
import sys
import wave
from pathlib import Path

import numpy as np
import pytest

import echopipe

ROOT = Path(__file__).resolve().parents[2]
LAB = ROOT / "networks" / "lab.toml"
# The command line the Rust tests built (scripts/test sets it); else the release build.
CLI = os.environ.get("ECHOPIPE_BIN", str(ROOT / "target" / "release" / "echopipe"))


def cli(*args):
    done = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    return done


def ok(*args):
    done = cli(*args)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def lab_cli(tmp_path_factory):
    """A lab survey (seed 3) made, detected and localized by the command line."""
    d = tmp_path_factory.mktemp("cli") / "lab"
    ok("simulate", LAB, "--seed", 3, "--out", d)
    ok("detect", d)
    ok("localize", d, "--algorithm", "echo-slam")
    return d


def test_simulate_detect_localize_equal_the_command_line(lab_cli, tmp_path):
    net = echopipe.Network.from_file(LAB)
    survey = echopipe.simulate(net, seed=3)
    # Recordings: the CLI's WAVs are float32 of the same samples.
    loaded = echopipe.load_survey(lab_cli)
    assert survey.recordings.shape == loaded.recordings.shape
    assert np.array_equal(survey.recordings, loaded.recordings)
    assert survey.recording_names == loaded.recording_names
    # Echoes: identical distances and amplitudes.
    echoes = echopipe.detect(survey)
    cli_echoes = json.loads((lab_cli / "echoes.json").read_text())["recordings"]
    assert len(echoes) == len(cli_echoes)
    for (d, a), c in zip(echoes, cli_echoes):
        assert d.tolist() == c["distances_m"] and a.tolist() == c["amplitudes"]
    # Positions: identical to result.json.
    result = echopipe.localize(survey, echoes, algorithm="echo-slam")
    cli_result = json.loads((lab_cli / "localize_echo-slam" / "result.json").read_text())
    assert result.x_m.tolist() == [p["x_m"] for p in cli_result["poses"]]
    assert result.sigma_m.tolist() == [p["sigma_m"] for p in cli_result["poses"]]
    assert result.off_probability.tolist() == [p["off_probability"] for p in cli_result["poses"]]
    assert result.metrics == pytest.approx(cli_result["metrics"], rel=0, abs=0)
    assert echopipe.localize(survey).x_m.tolist() == result.x_m.tolist()   # echoes default to detect()
    # The truth: truth.json's positions, map and arrivals.
    truth = json.loads((lab_cli / "truth.json").read_text())
    assert survey.truth["x_m"].tolist() == [p["x_m"] for p in truth["poses"]]
    assert survey.truth["map_positions_m"].tolist() == truth["map"]["positions_m"]
    assert survey.truth["minor_reflectors_m"].tolist() == truth["minor_reflectors_m"]
    for mine, theirs in zip(survey.truth["arrivals"], truth["poses"]):
        assert np.allclose(mine["distance_m"], theirs["arrivals"]["distance_m"], rtol=0, atol=1e-6)
        assert mine["kind"] == theirs["arrivals"]["kind"]
    # save() writes what the CLI writes: the same recordings and truth.
    survey.save(tmp_path / "py")
    for name in ["rec_0000.wav", "rec_0007.wav", "truth.json", "survey.toml"]:
        assert (tmp_path / "py" / name).read_bytes() == (lab_cli / name).read_bytes(), name


def test_arrays_have_the_documented_dtypes_and_shapes():
    net = echopipe.Network.from_file(LAB)
    ir = net.impulse_response(9.0)
    assert ir.samples.dtype == np.float64 and ir.samples.ndim == 1 and ir.sample_rate_hz == 16000
    n = len(ir.arrivals["delay_s"])
    assert n > 0
    for col in ["distance_m", "amplitude", "order", "kind", "static"]:
        assert len(ir.arrivals[col]) == n
    assert ir.arrivals["order"].dtype == np.uint32
    assert ir.arrivals["distance_m"].dtype == np.float64
    assert np.allclose(ir.arrivals["distance_m"], 343.0 * ir.arrivals["delay_s"] / 2)
    survey = echopipe.simulate(net, seed=1, step_m=4.0)
    assert survey.recordings.dtype == np.float64 and survey.recordings.ndim == 2
    assert survey.recordings.shape[0] == len(survey.odometry_m) == len(survey.true_x_m)
    assert net.features["position_m"].tolist() == [0.0, 21.6, 27.6]
    assert net.features["kind"] == ["manhole", "junction", "manhole"]
    frame = ir.to_pandas()
    assert list(frame.columns) == ["delay_s", "distance_m", "amplitude", "order", "kind", "static"]
    with_direct = net.impulse_response(9.0, direct=True)
    assert with_direct.samples[0] - ir.samples[0] == 1.0 and np.array_equal(with_direct.samples[1:], ir.samples[1:])
    # The DFT of the exact response (direct sound added) is the exact transfer function, on a
    # pipe whose response ends within the window (a closed end and an anechoic one).
    pipe = echopipe.Network.from_toml(
        '[synthesis]\nduration_s = 0.1\n[[nodes]]\nid = "A"\nkind = "closed_end"\n[[nodes]]\nid = "B"\nkind = "open_end"\n'
        'reflection = 0.0\n[[pipes]]\nid = "p"\nfrom = "A"\nto = "B"\nlength_m = 4.0\n'
    )
    exact = pipe.impulse_response(0.3, method="exact", direct=True).samples
    spectrum = np.fft.rfft(exact)
    freqs = np.fft.rfftfreq(len(exact), 1 / 16000)
    band = (freqs > 100) & (freqs < 6000)  # below, the wall loss's slow √f tail outlasts 0.1 s
    h = pipe.transfer_function(0.3, freqs[band])
    assert h.dtype == np.complex128
    assert np.max(np.abs(spectrum[band] - h)) < 1e-5


def test_errors_are_python_exceptions_with_the_command_lines_message(tmp_path):
    bad = LAB.read_text().replace("length_m = 21.6", "length_m = -21.6", 1)
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    with pytest.raises(ValueError) as e:
        echopipe.Network.from_file(path)
    message = str(e.value)
    assert "bad.toml" in message and "length_m" in message
    assert message in cli("network", path).stderr
    with pytest.raises(TypeError, match="stepm"):
        echopipe.simulate(echopipe.Network.from_file(LAB), stepm=2.0)
    with pytest.raises(ValueError, match="step_m"):
        echopipe.simulate(echopipe.Network.from_file(LAB), step_m=-1.0)
    with pytest.raises(OSError, match="nowhere"):
        echopipe.load_survey(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="algorithm must be one of"):
        survey = echopipe.simulate(echopipe.Network.from_file(LAB), step_m=8.0)
        echopipe.localize(survey, echopipe.detect(survey), algorithm="magic")
    with pytest.raises(ValueError, match="off the route|outside"):
        echopipe.Network.from_file(LAB).impulse_response(100.0)
    with pytest.raises(ValueError, match="junction must be"):
        echopipe.Network.from_file(LAB).transfer_function(9.0, [500.0], junction="tee")
    with pytest.raises(ValueError, match="frequencies_hz must be positive"):
        echopipe.Network.from_file(LAB).transfer_function(9.0, [500.0, -1.0])


def python_examples(markdown):
    return re.findall(r"```python\n(.*?)```", markdown, flags=re.S)


def test_every_python_example_of_the_formats_doc_runs(tmp_path):
    d = tmp_path / "lab"
    ok("simulate", LAB, "--labels", "full", "--sample-format", "pcm16", "--out", d)
    ok("detect", d)
    ok("localize", d, "--algorithm", "echo-slam")
    examples = python_examples((ROOT / "docs" / "formats.md").read_text())
    assert len(examples) >= 6
    for code in examples:
        exec(compile(code.replace("DIR", str(d)), "docs/formats.md", "exec"), {})


def test_the_readme_example_runs(tmp_path):
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## From Python", 1)[1].split("\n## ", 1)[0]
    code = python_examples(section)[0]
    os.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {})


def test_the_example_script_runs():
    done = subprocess.run([sys.executable, str(ROOT / "python" / "examples" / "quickstart.py")], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert "error rate" in done.stdout


def test_a_pcm16_recording_reads_as_the_float_one_to_16_bits(lab_cli, tmp_path):
    d = tmp_path / "pcm"
    ok("simulate", LAB, "--seed", 3, "--sample-format", "pcm16", "--out", d)
    with wave.open(str(d / "rec_0002.wav")) as w:
        assert (w.getnchannels(), w.getsampwidth(), w.getframerate()) == (1, 2, 16000)
        x = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2") / 32768.0
    f = echopipe.load_survey(lab_cli).recordings[2]
    assert np.max(np.abs(x - f)) <= 0.5 / 32768 + 1e-12


def test_a_survey_from_arrays_localizes_like_the_simulated_one():
    net = echopipe.Network.from_file(LAB)
    sim = echopipe.simulate(net, seed=2)
    mine = echopipe.Survey.from_arrays(sim.recordings, sim.chirp, sim.sample_rate_hz, sim.odometry_m, net.route_length_m,
                                       sigma_u_m=0.5, start_position_m=0.5, pipe_diameter_m=sim.pipe_diameter_m)
    assert mine.recording_names == sim.recording_names
    assert sim.pipe_diameter_m is not None and mine.pipe_diameter_m == sim.pipe_diameter_m
    a, b = echopipe.detect(sim), echopipe.detect(mine)
    assert all(np.array_equal(x[0], y[0]) for x, y in zip(a, b))
    assert echopipe.localize(mine, b).x_m.tolist() == echopipe.localize(sim, a).x_m.tolist()


def test_bad_arrays_are_clear_exceptions():
    net = echopipe.Network.from_file(LAB)
    sim = echopipe.simulate(net, seed=2, step_m=6.0)
    args = (sim.chirp, 16000, sim.odometry_m, 27.6, 0.5)
    with pytest.raises(TypeError, match="int16"):
        echopipe.Survey.from_arrays((sim.recordings * 32767).astype(np.int16), *args)
    with pytest.raises(ValueError, match="2-D"):
        echopipe.Survey.from_arrays(sim.recordings[0], *args)
    bad = sim.recordings.copy()
    bad[1, 7] = np.nan
    with pytest.raises(ValueError, match="rec_0001.wav: sample 7"):
        echopipe.Survey.from_arrays(bad, *args)
    with pytest.raises(ValueError, match="odometry_m"):
        echopipe.Survey.from_arrays(sim.recordings, sim.chirp, 16000, sim.odometry_m[:-1], 27.6, 0.5)
    with pytest.raises(ValueError, match="sigma_z_m"):
        echopipe.Survey.from_arrays(sim.recordings, *args, sigma_z_m=-1.0)
    with pytest.raises(ValueError, match="longer than the recordings"):
        echopipe.detect(echopipe.Survey.from_arrays(sim.recordings[:, :100], *args))


def test_the_dask_path_on_a_local_cluster_equals_the_serial_run():
    from dask.distributed import Client, LocalCluster

    import echopipe.dask

    serial = echopipe.survey_rows(LAB, seeds=[1, 2, 3, 4], sigma_u_m=0.5)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        parallel = echopipe.dask.survey_rows(client, LAB, seeds=[1, 2, 3, 4], sigma_u_m=0.5)
    assert parallel.equals(serial), (parallel, serial)
    assert list(serial.seed) == [1, 2, 3, 4] and (serial.poses > 10).all()
    assert serial.expected_error_rate.between(0, 1).all()


def test_sweep_returns_the_command_lines_sweep_csv(tmp_path):
    import pandas as pd

    ok("sweep", "--figure", "7a", "--trials", 2, "--out", tmp_path / "sw")
    cli_rows = pd.read_csv(tmp_path / "sw" / "sweep.csv")
    rows = echopipe.sweep("7a", trials=2)
    assert rows.equals(cli_rows)
    assert echopipe.Network.shipped("lab").route_length_m == 27.6
    with pytest.raises(ValueError, match="lab, long_pipe"):
        echopipe.Network.shipped("nosuch")
    with pytest.raises(ValueError, match="figure must be one of"):
        echopipe.sweep("9z")


def test_detect_takes_front_end_settings_as_keywords():
    survey = echopipe.simulate(echopipe.Network.from_file(LAB), seed=2, step_m=4.0)
    default = sum(len(d) for d, _ in echopipe.detect(survey))
    strict = sum(len(d) for d, _ in echopipe.detect(survey, threshold=0.2))
    assert strict < default
    with pytest.raises(TypeError, match="treshold"):
        echopipe.detect(survey, treshold=0.2)
    with pytest.raises(ValueError, match="envelope"):
        echopipe.detect(survey, envelope="box")


def test_bench_returns_the_command_lines_bench_csv(tmp_path):
    import pandas as pd

    ok("bench", LAB, "--seeds", 2, "--sigma-u", "0.5", "--priors", "x0", "--out", tmp_path / "b")
    cli_rows = pd.read_csv(tmp_path / "b" / "bench.csv")
    rows = echopipe.bench(LAB, seeds=2, sigma_u_m=[0.5], priors="x0")
    timing = [c for c in cli_rows.columns if c.endswith("_s") and "time" in c]
    assert rows.drop(columns=timing).equals(cli_rows.drop(columns=timing))


def test_to_svg_draws_what_the_command_line_draws(tmp_path):
    svg = echopipe.Network.from_file(LAB).to_svg()
    ok("network", LAB, "--svg", tmp_path / "plan.svg")
    assert svg.startswith("<svg") and svg == (tmp_path / "plan.svg").read_text()


def test_a_damaged_survey_folder_is_a_clear_exception(lab_cli, tmp_path):
    import shutil

    d = tmp_path / "lab"
    shutil.copytree(lab_cli, d)
    (d / "rec_0004.wav").unlink()
    with pytest.raises(OSError, match="rec_0004.wav"):
        echopipe.load_survey(d)
    # A recording at another rate than survey.toml's (8 kHz PCM written with the wave module).
    with wave.open(str(d / "rec_0004.wav"), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes(np.zeros(12000, dtype="<i2").tobytes())
    with pytest.raises(ValueError, match="rec_0004.wav.*8000 Hz"):
        echopipe.load_survey(d)
