"""The cost of calling EchoPipe from Python, against the command line doing the same work in
the same run on the same machine.

1. A 100-recording survey of the lab pipe (0.24 m steps), simulate + detect + localize:
   the Python calls against the three CLI commands (which also write and read the files).
2. Impulse responses of street.toml at order 4 in a Python loop, against the Rust benchmark's
   loop (`cargo bench -p echopipe-sim --bench synthesis -- impulse_response`), one core.

Run from the repository root after `pip install ./python`:
    python python/benches/overhead.py [path/to/echopipe]
"""

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import echopipe

cli = sys.argv[1] if len(sys.argv) > 1 else "target/release/echopipe"
survey_file = Path(tempfile.mkdtemp()) / "s.toml"
survey_file.write_text("[survey]\nstep_m = 0.24\n")


def best(f, n=3):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def python_run():
    net = echopipe.Network.from_file("networks/lab.toml")
    s = echopipe.simulate(net, seed=1, step_m=0.24)
    assert len(s.recording_names) >= 95
    echopipe.localize(s, echopipe.detect(s))


def cli_run():
    d = Path(tempfile.mkdtemp()) / "lab"
    for args in (["simulate", "lab", "--survey", survey_file, "--out", d], ["detect", d], ["localize", d]):
        subprocess.run([cli, *map(str, args)], check=True, capture_output=True)


py, sh = best(python_run), best(cli_run)
print(f"100-recording lab survey, simulate + detect + localize: Python {py:.3f} s, CLI {sh:.3f} s: ratio {py / sh:.2f}")

net = echopipe.Network.from_file("networks/street.toml")
xs = [1.0 + (0.37 * i) % 39.0 for i in range(200)]
t = best(lambda: [net.impulse_response(x, max_order=4) for x in xs], n=2)
print(f"street order 4 impulse responses from a Python loop: {len(xs) / t:.0f} per s (compare cargo bench impulse_response/street_order4_one_core)")
