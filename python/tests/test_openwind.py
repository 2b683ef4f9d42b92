"""The exact network solve against openwind (INRIA), an independent acoustics code.

openwind computes input impedances of ducts by the transfer-matrix method with the full
Zwikker-Kosten (Bessel) visco-thermal losses and its own air model. At the robot, the pressure
response in units of the direct sound is H = 2 z_L z_R / (z_L + z_R), z_L and z_R the
normalised impedances looking left and right (docs/physics.md §4), which EchoPipe gives as
``Network.transfer_function``. Both codes take the air at 20 °C, 50 % relative humidity and
420 ppm of CO2 from the same fits (docs/physics.md §7).

Resonances and bandwidths are read identically from both responses: a quadratic fit of 1/H
around each maximum of |H| on a 0.05 Hz grid, whose root is the pole f0 + jB/2.
"""

import warnings

import numpy as np
import pytest

import echopipe

# A test dependency (python/pyproject.toml, extra "test"): missing, the module fails, not skips.
from openwind import ImpedanceComputation

R = 0.075
FREQS = np.arange(100.0, 1300.0, 0.05)
AIR = dict(temperature=20, humidity=0.5, carbon=4.2e-4, losses=True, compute_method="TMM")


def impedance(length, end, radius=R, holes=None, chart=None, note=None):
    """openwind's input impedance of a cylinder, normalised by rho c / S."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        args = (holes, chart) if holes else ()
        kw = dict(note=note) if note else {}
        ic = ImpedanceComputation(FREQS, [[0.0, radius], [length, radius]], *args, radiation_category=end, **kw, **AIR)
    return ic.impedance / ic.Zc


def closed(length, radius=R):
    return impedance(length, "closed", radius)


def through(z_load, length):
    """The impedance of a load seen through a uniform pipe, from openwind's impedances of the
    pipe closed (zeta coth(GL)) and open (zeta tanh(GL)): transmission-line algebra only."""
    zc, zo = closed(length), impedance(length, "perfectly_open")
    zeta = np.sqrt(zc * zo)
    zeta = np.where(zeta.real < 0, -zeta, zeta)
    t = zo / zeta
    return zeta * (z_load + zeta * t) / (zeta + z_load * t)


def driving_point(zl, zr):
    return 2 * zl * zr / (zl + zr)


def layout(branch, diameter=0.15):
    pipes = (
        [("a", "A", "J", 6.0), ("b", "J", "B", 4.0), ("lat", "J", "E", 2.2)] if branch else [("a", "A", "B", 10.0)]
    )
    nodes = [("A", "closed_end"), ("B", "closed_end")] + ([("J", "junction"), ("E", "closed_end")] if branch else [])
    text = "[medium]\ntemperature_c = 20.0\nrelative_humidity = 0.5\n"
    text += "".join(f'[[nodes]]\nid = "{i}"\nkind = "{k}"\n' for i, k in nodes)
    text += "".join(f'[[pipes]]\nid = "{i}"\nfrom = "{a}"\nto = "{b}"\nlength_m = {l}\ndiameter_m = {diameter}\n' for i, a, b, l in pipes)
    text += '[route]\nfrom = "A"\nto = "B"\n'
    return echopipe.Network.from_toml(text, "openwind-comparison")


def poles(h, half_window=10):
    """(f0, bandwidth) of each resonance of h on FREQS."""
    a = np.abs(h)
    out = []
    for i in range(half_window, len(FREQS) - half_window):
        if a[i] >= a[i - 1] and a[i] > a[i + 1] and a[i] == a[i - half_window : i + half_window + 1].max():
            s = slice(i - half_window, i + half_window + 1)
            roots = np.roots(np.polyfit(FREQS[s] - FREQS[i], 1.0 / h[s], 2))
            p = roots[np.argmin(np.abs(roots))] + FREQS[i]
            out.append((p.real, 2 * abs(p.imag)))
    return np.array(out)


def compare(h, reference):
    """(resonances, worst relative resonance error, worst relative bandwidth error, dB rms)."""
    ref, got = poles(reference), poles(h)
    assert len(ref) == len(got), f"{len(got)} resonances against openwind's {len(ref)}"
    res = np.abs(got[:, 0] / ref[:, 0] - 1)
    bw = np.abs(got[:, 1] / ref[:, 1] - 1)
    db = np.sqrt(np.mean((20 * np.log10(np.abs(h) / np.abs(reference))) ** 2))
    return len(ref), res.max(), bw.max(), db


@pytest.fixture(scope="module")
def left():
    return closed(0.5)


def test_straight_closed_pipe_matches_openwind(left):
    h = layout(False).transfer_function(0.5, FREQS)
    n, res, bw, db = compare(h, driving_point(left, closed(9.5)))
    assert n > 60
    assert res < 2e-5, res
    assert bw < 2e-3, bw
    assert db < 0.05, db


def test_doubled_wall_loss_matches_openwind():
    # Halving the radius doubles the first-order loss per metre (exactly, in both codes).
    r = R / 2
    h = layout(False, diameter=2 * r).transfer_function(0.5, FREQS)
    n, res, bw, db = compare(h, driving_point(closed(0.5, r), closed(9.5, r)))
    assert n > 60
    assert res < 2e-5, res
    assert bw < 2e-3, bw
    assert db < 0.05, db


def test_closed_side_branch_matches_openwind_with_a_plane_wave_junction(left):
    # The plane-wave junction: pressure continuity and flow conservation, composed from
    # openwind's pipe impedances (the branch and the rest of the main in parallel at 6 m).
    zb, zrest = closed(2.2), closed(4.0)
    right = through(zb * zrest / (zb + zrest), 5.5)
    h = layout(True).transfer_function(0.5, FREQS, junction="plane_wave")
    n, res, bw, db = compare(h, driving_point(left, right))
    assert n > 70
    assert res < 2e-5, res
    assert bw < 2e-3, bw
    assert db < 0.05, db


def test_t_joint_masses_match_openwinds_dubos_t_joint(left):
    holes = [["label", "position", "chimney", "radius", "radius_out"], ["b1", 5.5, 2.2, R, R]]
    chart = [["label", "closed"], ["b1", "x"]]
    reference = driving_point(left, impedance(9.5, "closed", holes=holes, chart=chart, note="closed"))
    net = layout(True)
    n, res, bw, db = compare(net.transfer_function(0.5, FREQS, junction="t_joint"), reference)
    assert n > 70
    assert res < 2e-4, res
    assert db < 0.05, db
    # The masses matter at this tolerance: the plane-wave junction misses some resonance by more.
    plane = poles(net.transfer_function(0.5, FREQS, junction="plane_wave"))
    ref = poles(reference)
    nearest = np.array([plane[np.argmin(np.abs(plane[:, 0] - f)), 0] for f in ref[:, 0]])
    assert np.max(np.abs(nearest / ref[:, 0] - 1)) > 2e-4
