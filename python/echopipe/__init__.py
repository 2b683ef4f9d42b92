"""EchoPipe from Python: simulate sound in buried pipe networks and localize a robot from echoes.

The same library as the ``echopipe`` command line, so the numbers are the CLI's on the same
seed. Bad input raises ``ValueError`` with the CLI's message (file, table, field), an unknown
keyword setting ``TypeError``, a file that cannot be read ``OSError``.

>>> import echopipe
>>> net = echopipe.Network.from_file("networks/lab.toml")
>>> survey = echopipe.simulate(net, seed=1)
>>> result = echopipe.localize(survey, echopipe.detect(survey))
>>> result.metrics["error_rate"]
0.0
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from . import _native

__all__ = ["Network", "ImpulseResponse", "Survey", "Localization", "simulate", "load_survey", "detect", "localize", "survey_row", "survey_rows", "sweep", "bench"]


@dataclass(frozen=True)
class ImpulseResponse:
    """An impulse response with its labelled arrivals, as ``echopipe ir`` writes ``ir.wav``.

    ``samples`` is float64, one per sample at ``sample_rate_hz`` from t = 0: the echoes, plus the
    direct sound (a unit pulse at t = 0) if asked for, with the pre-ringing of echoes that
    arrive within a few samples of t = 0 folded circularly into the last samples (so that the
    DFT of ``samples`` is the network's transfer function); ``arrivals`` holds columns of
    equal length: ``delay_s``, ``distance_m``, ``amplitude`` (float64 arrays), ``order``
    (uint32 array), ``kind`` and ``static`` (lists).
    """

    samples: np.ndarray
    sample_rate_hz: int
    arrivals: dict

    def to_pandas(self):
        """The arrivals as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.arrivals)


class Network:
    """A validated pipe network (a TOML layout). Use :meth:`from_file` or :meth:`from_toml`."""

    def __init__(self, native):
        self._native = native

    @staticmethod
    def from_file(path) -> "Network":
        """Reads and validates a layout file; raises ValueError naming file, table and field."""
        return Network(_native.NativeNetwork.from_file(str(path)))

    @staticmethod
    def shipped(name: str) -> "Network":
        """A layout built into the package: lab, long_pipe, paper_example or street."""
        return Network(_native.NativeNetwork.shipped(name))

    @staticmethod
    def from_toml(text: str, source: str = "<string>") -> "Network":
        """Parses and validates layout text; ``source`` names it in errors."""
        return Network(_native.NativeNetwork.from_toml(text, source))

    @property
    def name(self) -> str:
        return self._native.name

    @property
    def warnings(self) -> list:
        """Values accepted but implausible (a likely wrong unit)."""
        return self._native.warnings

    @property
    def route_length_m(self) -> float:
        """Length of the default route in m."""
        return self._native.route_length_m

    @property
    def features(self) -> dict:
        """The default route's map: ``id`` and ``kind`` (lists: a node's kind, e.g. manhole or
        junction, or "feature" for one along a pipe), ``position_m`` and ``lateral_length_m``
        (float64)."""
        return self._native.features()

    def to_svg(self) -> str:
        """The plan of the layout as SVG text (pipe widths by diameter, the route in colour), as
        ``echopipe network --svg`` draws it."""
        return self._native.to_svg()

    def impulse_response(
        self,
        x_m: float,
        method: str = "paths",
        max_order: Optional[int] = None,
        sample_rate_hz: Optional[int] = None,
        junction: Optional[str] = None,
        direct: bool = False,
    ) -> ImpulseResponse:
        """The impulse response at ``x_m`` m along the default route (``method``: "paths" or
        "exact"; ``junction``: "plane_wave" or "t_joint", default the layout's; ``direct``: add
        the direct sound)."""
        samples, fs, arrivals = self._native.impulse_response(float(x_m), method, max_order, sample_rate_hz, junction, bool(direct))
        return ImpulseResponse(samples, fs, arrivals)

    def transfer_function(self, x_m: float, frequencies_hz, junction: Optional[str] = None, direct: bool = True) -> np.ndarray:
        """The exact plane-wave pressure response at ``x_m`` m along the default route, at the
        real ``frequencies_hz`` (complex128), in units of the direct sound: 1 + H with
        ``direct``, the echo part H without. Any frequency resolution, no band limit."""
        f = np.ascontiguousarray(frequencies_hz, dtype=np.float64).ravel()
        return self._native.transfer_function(float(x_m), f, junction, bool(direct))


class Survey:
    """Recordings and what the robot knows; ``true_x_m`` when the truth is known.

    ``recordings`` is a float64 array of shape (poses, samples) at full scale ±1, ``chirp`` and
    ``odometry_m`` float64 arrays.
    """

    def __init__(self, native):
        self._native = native

    @property
    def sample_rate_hz(self) -> int:
        return self._native.sample_rate_hz

    @property
    def pipe_diameter_m(self) -> Optional[float]:
        """Bore of the robot's pipe in m, when the survey gives it (detection then removes
        the wall's dispersion from echo distances)."""
        return self._native.pipe_diameter_m

    @property
    def recordings(self) -> np.ndarray:
        return self._native.recordings

    @property
    def recording_names(self) -> list:
        return self._native.recording_names

    @property
    def chirp(self) -> np.ndarray:
        return self._native.chirp

    @property
    def odometry_m(self) -> np.ndarray:
        return self._native.odometry_m

    @property
    def true_x_m(self) -> Optional[np.ndarray]:
        return self._native.true_x_m

    @property
    def truth(self) -> Optional[dict]:
        """The truth when known: ``x_m``, ``map_positions_m``, ``map_lateral_lengths_m``,
        ``minor_reflectors_m`` (joints and bends; float64) and ``arrivals``, per pose the columns truth.json lists (delay_s, distance_m, amplitude,
        order, kind, static)."""
        return self._native.truth

    def save(self, directory, force: bool = False) -> None:
        """Writes exactly what ``echopipe simulate`` writes (a simulated survey only)."""
        self._native.save(str(directory), force)

    @staticmethod
    def from_arrays(recordings, chirp, sample_rate_hz: int, odometry_m, route_length_m: float, sigma_u_m: float,
                    sigma_z_m: Optional[float] = None, start_position_m: float = 0.0, end_position_m: Optional[float] = None,
                    speed_of_sound_mps: Optional[float] = None, pipe_diameter_m: Optional[float] = None) -> "Survey":
        """A survey of recordings you made: ``recordings`` a float array (poses × samples, full
        scale ±1), ``chirp`` the emitted signal at the same rate, ``odometry_m`` the step before
        each recording (0 for the first). Integer audio is refused (scale it to ±1 first).
        ``sigma_z_m`` and ``speed_of_sound_mps`` default to the library's (0.1 m, 343 m/s).
        ``pipe_diameter_m``, the bore of the pipe, lets detection take the wall's dispersion out
        of the echo distances (as survey.toml's field does); without it they are ranged at c."""
        recordings = _float_samples(recordings, "recordings", 2)
        chirp = _float_samples(chirp, "chirp", 1)
        native = _native.survey_from_arrays(recordings, chirp, int(sample_rate_hz), [float(v) for v in np.asarray(odometry_m).ravel()],
                                            float(route_length_m), float(sigma_u_m), None if sigma_z_m is None else float(sigma_z_m),
                                            float(start_position_m), None if end_position_m is None else float(end_position_m),
                                            None if speed_of_sound_mps is None else float(speed_of_sound_mps),
                                            None if pipe_diameter_m is None else float(pipe_diameter_m))
        return Survey(native)


def _float_samples(x, name: str, ndim: int) -> np.ndarray:
    """``x`` as a C-contiguous float64 array of ``ndim`` dimensions, or a clear exception."""
    a = np.asarray(x)
    if a.dtype.kind in "iu":
        raise TypeError(f"{name}: {a.dtype} samples; give floats at full scale ±1 (for int16 audio, x / 32768)")
    if a.dtype.kind != "f":
        raise TypeError(f"{name}: expected float samples, got dtype {a.dtype}")
    if a.ndim != ndim:
        shape = "(poses, samples)" if ndim == 2 else "(samples,)"
        raise ValueError(f"{name}: expected a {ndim}-D array {shape}, got shape {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


@dataclass(frozen=True)
class Localization:
    """Positions ``x_m``, their σ ``sigma_m`` (echo-slam's: half the half-width of the interval
    around ``x_m`` that holds 95.45 % of the pose's mixture of competing associations, so that
    ``x_m`` ± 2σ holds what a Gaussian's would) and each one's probability
    ``off_probability`` to lie more than 0.5 m off (float64, one per pose; its mean is the error
    rate the estimate expects), the mapped ``features`` as (kind, x_m, l_m, probability),
    ``warnings``, and ``metrics`` (error_rate, median/mean/max error) when the survey's truth is
    known."""

    x_m: np.ndarray
    sigma_m: np.ndarray
    off_probability: np.ndarray
    features: list
    warnings: list
    metrics: Optional[dict] = field(default=None)


def simulate(net: Network, **settings) -> Survey:
    """Simulates a survey of ``net``'s default route, as ``echopipe simulate``.

    Keywords are ``[survey]`` settings (``seed``, ``step_m``, ``snr_db``, ``sigma_u_m``, …) on top
    of the layout's own; an unknown one raises TypeError.
    """
    return Survey(_native.simulate(net._native, **settings))


def load_survey(directory) -> Survey:
    """Reads a survey folder: survey.toml, the chirp, the recordings, and truth.json if present."""
    return Survey(_native.load_survey(str(directory)))


def detect(survey: Survey, **settings) -> list:
    """The sensing front end, as ``echopipe detect``: per recording (distances_m, amplitudes),
    float64 arrays. Keywords are front-end settings (threshold, min_separation_m, prominence,
    noise_factor, blank_m, max_range_m, lambda, band_hz, band_order, envelope "rms"|"hilbert");
    an unknown one raises TypeError."""
    return _native.detect(survey._native, **settings)


def localize(survey: Survey, echoes: Optional[list] = None, algorithm: str = "echo-slam", priors: str = "start") -> Localization:
    """Localizes from per-recording (distances_m, amplitudes) — by default those
    :func:`detect` finds — as ``echopipe localize``.

    ``algorithm``: echo-slam, advanced, simple, odometry, odometry-ends or loop-closure;
    ``priors``: "start" (x₀ known) or "start_and_end".
    """
    if echoes is None:
        echoes = detect(survey)
    pairs = [(np.asarray(d, dtype=float).tolist(), np.asarray(a, dtype=float).tolist()) for d, a in echoes]
    x, sigma, off, features, warnings, metrics = _native.localize(survey._native, pairs, algorithm, priors)
    return Localization(x, sigma, off, features, warnings, metrics)


def survey_row(network_toml: str, seed: int, algorithm: str = "echo-slam", priors: str = "start", **settings) -> dict:
    """Simulates, detects and localizes one survey of the layout ``network_toml`` (TOML text):
    one plain row (seed, poses, error_rate, median_error_m, mean_error_m, max_error_m,
    within_2sigma, and expected_error_rate: the error rate the estimate claims, the mean of its
    poses' chance to lie more than 0.5 m off) — the unit of work :mod:`echopipe.dask` sends to
    a worker."""
    net = Network.from_toml(network_toml)
    survey = simulate(net, seed=seed, **settings)
    result = localize(survey, detect(survey), algorithm=algorithm, priors=priors)
    error = np.abs(result.x_m - survey.true_x_m)
    return {
        "seed": seed,
        "poses": len(result.x_m),
        **result.metrics,
        "within_2sigma": float(np.mean(error <= 2 * result.sigma_m)),
        "expected_error_rate": float(np.mean(result.off_probability)),
    }


def survey_rows(network, seeds, algorithm: str = "echo-slam", priors: str = "start", **settings):
    """:func:`survey_row` for each seed, in this process, as a pandas DataFrame (the serial twin
    of :func:`echopipe.dask.survey_rows`)."""
    import pandas as pd

    text = layout_text(network)
    return pd.DataFrame([survey_row(text, seed, algorithm, priors, **settings) for seed in seeds])


def layout_text(network) -> str:
    """A layout as TOML text: ``network`` is a layout file's path, or the text itself."""
    from pathlib import Path

    return Path(network).read_text() if Path(str(network)).is_file() else str(network)


def sweep(figure: str, network="long_pipe", trials: Optional[int] = None, seed: int = 1):
    """The paper's evaluation (``figure``: 7a–7d, 8a–8d, table2, noise1, noise2) on the
    measurement-level simulator, as ``echopipe sweep``: the rows of its sweep.csv as a pandas
    DataFrame. ``network`` is a :class:`Network`, a layout path, or a shipped layout's name."""
    import io

    import pandas as pd

    if not isinstance(network, Network):
        from pathlib import Path

        network = Network.from_file(network) if Path(str(network)).is_file() else Network.shipped(str(network))
    return pd.read_csv(io.StringIO(_native.sweep(figure, network._native, trials, seed)))


def bench(layouts, seeds: int = 10, first_seed: int = 1, sigma_u_m=(0.1, 0.5, 1.0), priors: str = "both"):
    """The end-to-end benchmark (simulate, detect, localize with every algorithm) on layout
    files, as ``echopipe bench FILES``: the rows of its bench.csv as a pandas DataFrame.
    ``priors``: "x0", "ends" or "both"."""
    import io

    import pandas as pd

    paths = [str(p) for p in ([layouts] if isinstance(layouts, (str, bytes)) or hasattr(layouts, "__fspath__") else layouts)]
    return pd.read_csv(io.StringIO(_native.bench(paths, int(seeds), int(first_seed), [float(v) for v in sigma_u_m], priors)))
