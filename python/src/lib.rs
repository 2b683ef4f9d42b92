//! `echopipe._native`: the Python bindings. Every call goes through the same library functions
//! as the command line, so the numbers are the CLI's on the same seed; heavy work runs with the
//! GIL released. Errors become `ValueError` (bad input, with the CLI's message naming file,
//! table and field), `TypeError` (an unknown keyword setting) or `OSError` (a file that cannot be
//! read or written). The Python package `echopipe` wraps these in documented classes.

use localize::dataset::echoes::{Echoes, RecordingEchoes};
use localize::dataset::truth::Truth;
use localize::sensing::{FrontEndSettings, LoadedSurvey};
use localize::slam::baselines::{DEFAULT_RECOGNITION_RANGE_M, LoopClosureTruth};
use localize::slam::metrics::metrics;
use localize::slam::{Algorithm, Input, Localizer, Priors};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sim::acoustics::settings::{JunctionModel, SynthesisMethod};
use sim::acoustics::synthesizer::Synthesizer;
use sim::robot::dataset::{SimulatedSurvey, WriteOptions, simulate_survey};
use sim::robot::settings::SurveySettings;
use sim::scenario::Scenario;
use std::path::{Path, PathBuf};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A simulator error as the Python exception a user expects.
fn sim_error(e: sim::error::SimError) -> PyErr {
    match e {
        sim::error::SimError::Io { .. } | sim::error::SimError::File(localize::LocalizeError::Io { .. }) => {
            PyOSError::new_err(e.to_string())
        }
        other => value_error(other),
    }
}

fn localize_error(e: localize::LocalizeError) -> PyErr {
    match e {
        localize::LocalizeError::Io { .. } => PyOSError::new_err(e.to_string()),
        other => value_error(other),
    }
}

/// Arrivals as columns (delay_s, distance_m, amplitude, order as numpy arrays; kind, static
/// as lists), the layout of truth.json's.
fn arrival_columns<'py>(py: Python<'py>, a: &[localize::dataset::truth::Arrival]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("delay_s", a.iter().map(|x| x.delay_s).collect::<Vec<_>>().into_pyarray(py))?;
    d.set_item("distance_m", a.iter().map(|x| x.distance_m).collect::<Vec<_>>().into_pyarray(py))?;
    d.set_item("amplitude", a.iter().map(|x| x.amplitude).collect::<Vec<_>>().into_pyarray(py))?;
    d.set_item("order", a.iter().map(|x| x.order).collect::<Vec<_>>().into_pyarray(py))?;
    d.set_item("kind", a.iter().map(|x| x.kind.name()).collect::<Vec<_>>())?;
    d.set_item("static", a.iter().map(|x| x.is_static).collect::<Vec<_>>())?;
    Ok(d)
}

/// A validated pipe network.
#[pyclass(module = "echopipe._native", frozen)]
struct NativeNetwork {
    sc: Scenario,
}

#[pymethods]
impl NativeNetwork {
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        py.allow_threads(|| Scenario::from_file(&path)).map(|sc| Self { sc }).map_err(sim_error)
    }

    #[staticmethod]
    fn shipped(name: &str) -> PyResult<Self> {
        let text = sim::network::shipped::text(name).ok_or_else(|| {
            value_error(format!("{name}: no shipped layout of that name (they are: {})", sim::network::shipped::names().join(", ")))
        })?;
        Scenario::from_toml(text, &format!("networks/{name}.toml, built in"), Path::new(".")).map(|sc| Self { sc }).map_err(sim_error)
    }

    #[staticmethod]
    #[pyo3(signature = (text, source = "<string>"))]
    fn from_toml(text: &str, source: &str) -> PyResult<Self> {
        Scenario::from_toml(text, source, Path::new(".")).map(|sc| Self { sc }).map_err(sim_error)
    }

    #[getter]
    fn name(&self) -> &str {
        &self.sc.network.name
    }

    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.sc.network.warnings.clone()
    }

    #[getter]
    fn route_length_m(&self) -> PyResult<f64> {
        Ok(self.sc.network.default_route().map_err(sim_error)?.length_m)
    }

    /// The plan of the layout as SVG text, as `echopipe network --svg` draws it.
    fn to_svg(&self, py: Python<'_>) -> PyResult<String> {
        static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let route = self.sc.network.default_route().map_err(sim_error)?;
        let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("echopipe-plan-{}-{n}.svg", std::process::id()));
        py.allow_threads(|| {
            echopipe::plot::layout::draw(&self.sc.network, &route, &path).map_err(|e| PyOSError::new_err(format!("{e:#}")))?;
            let text = std::fs::read_to_string(&path).map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())));
            let _ = std::fs::remove_file(&path);
            text
        })
    }

    /// The default route's map: ids, kinds, positions and lateral lengths.
    fn features<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let route = self.sc.network.default_route().map_err(sim_error)?;
        let map = route.map(&self.sc.network);
        let d = PyDict::new(py);
        d.set_item("id", map.features.iter().map(|f| f.id.to_string()).collect::<Vec<_>>())?;
        // A node's kind as a layout names it (a lateral, `NODE>PIPE`, by its junction's); a
        // feature along a pipe (a blockage) is a "feature".
        let kind = |id: &str| {
            let node = id.split('>').next().unwrap_or(id);
            self.sc.network.node(node).map_or("feature", |n| self.sc.network.graph[n].kind.name())
        };
        d.set_item("kind", map.features.iter().map(|f| kind(&f.id)).collect::<Vec<_>>())?;
        d.set_item("position_m", map.positions_m().into_pyarray(py))?;
        d.set_item("lateral_length_m", map.lateral_lengths_m().into_pyarray(py))?;
        Ok(d)
    }

    /// (samples, sample rate, arrival columns) at route position `x_m`: the samples as in
    /// `ir.wav` (pre-ringing folded into the end; the direct sound added when `direct`).
    #[pyo3(signature = (x_m, method = "paths", max_order = None, sample_rate_hz = None, junction = None, direct = false))]
    #[allow(clippy::too_many_arguments)]
    fn impulse_response<'py>(
        &self,
        py: Python<'py>,
        x_m: f64,
        method: &str,
        max_order: Option<u32>,
        sample_rate_hz: Option<u32>,
        junction: Option<&str>,
        direct: bool,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, u32, Bound<'py, PyDict>)> {
        let mut s = self.sc.synthesis.clone().into_inner();
        if let Some(j) = junction {
            s.junction = junction_model(j)?;
        }
        s.method = match method {
            "paths" => SynthesisMethod::Paths,
            "exact" => SynthesisMethod::Exact,
            other => return Err(value_error(format!("method must be \"paths\" or \"exact\", got {other:?}"))),
        };
        s.max_order = max_order.unwrap_or(s.max_order);
        s.sample_rate_hz = sample_rate_hz.unwrap_or(s.sample_rate_hz);
        let s = s.check("impulse_response()").map_err(sim_error)?;
        let route = self.sc.network.default_route().map_err(sim_error)?;
        let fs = s.sample_rate_hz;
        let ir = py.allow_threads(|| Synthesizer::new(&self.sc.network, route, s).impulse_response(x_m)).map_err(sim_error)?;
        let d = arrival_columns(py, &ir.arrivals)?;
        Ok((ir.folded(if direct { 1.0 } else { 0.0 }).into_pyarray(py), fs, d))
    }

    /// The exact plane-wave transfer function at route position `x_m` and the real
    /// `frequencies_hz`: the echo part H, plus 1 (the direct sound) when `direct`.
    #[pyo3(signature = (x_m, frequencies_hz, junction = None, direct = true))]
    fn transfer_function<'py>(
        &self,
        py: Python<'py>,
        x_m: f64,
        frequencies_hz: numpy::PyReadonlyArray1<'_, f64>,
        junction: Option<&str>,
        direct: bool,
    ) -> PyResult<Bound<'py, PyArray1<numpy::Complex64>>> {
        let frequencies_hz = frequencies_hz.as_array().to_vec();
        if let Some(f) = frequencies_hz.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
            return Err(value_error(format!("frequencies_hz must be positive numbers of Hz, got {f}")));
        }
        if frequencies_hz.len() > 10_000_000 {
            return Err(value_error(format!("at most 10 000 000 frequencies at a time, got {}", frequencies_hz.len())));
        }
        let mut s = self.sc.synthesis.clone().into_inner();
        if let Some(j) = junction {
            s.junction = junction_model(j)?;
        }
        let s = s.check("transfer_function()").map_err(sim_error)?;
        let route = self.sc.network.default_route().map_err(sim_error)?;
        let h =
            py.allow_threads(|| Synthesizer::new(&self.sc.network, route, s).transfer_function(x_m, &frequencies_hz)).map_err(sim_error)?;
        let add = if direct { 1.0 } else { 0.0 };
        Ok(h.into_iter().map(|v| numpy::Complex64::new(v.re + add, v.im)).collect::<Vec<_>>().into_pyarray(py))
    }
}

/// A junction model by its layout name.
fn junction_model(name: &str) -> PyResult<JunctionModel> {
    match name {
        "plane_wave" => Ok(JunctionModel::PlaneWave),
        "t_joint" => Ok(JunctionModel::TJoint),
        other => Err(value_error(format!("junction must be \"plane_wave\" or \"t_joint\", got {other:?}"))),
    }
}

/// A survey: recordings and what the robot knows, with the truth when simulated.
#[pyclass(module = "echopipe._native")]
struct NativeSurvey {
    loaded: LoadedSurvey,
    truth: Option<Truth>,
    simulated: Option<SimulatedSurvey>,
}

#[pymethods]
impl NativeSurvey {
    #[getter]
    fn sample_rate_hz(&self) -> u32 {
        self.loaded.survey.sample_rate_hz
    }

    #[getter]
    fn pipe_diameter_m(&self) -> Option<f64> {
        self.loaded.survey.pipe_diameter_m
    }

    #[getter]
    fn recordings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.loaded.recordings.iter().map(|r| r.1.len()).max().unwrap_or(0);
        let rows: Vec<Vec<f64>> = self
            .loaded
            .recordings
            .iter()
            .map(|(_, x)| {
                let mut v = x.clone();
                v.resize(n, 0.0);
                v
            })
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(value_error)
    }

    #[getter]
    fn recording_names(&self) -> Vec<String> {
        self.loaded.recordings.iter().map(|r| r.0.clone()).collect()
    }

    #[getter]
    fn chirp<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.loaded.chirp.clone().into_pyarray(py)
    }

    #[getter]
    fn odometry_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.loaded.survey.recordings.iter().map(|r| r.odometry_m).collect::<Vec<_>>().into_pyarray(py)
    }

    #[getter]
    fn true_x_m<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.truth.as_ref().map(|t| t.poses.iter().map(|p| p.x_m).collect::<Vec<_>>().into_pyarray(py))
    }

    /// The truth, when known: true positions, the route map, and per pose its listed arrivals
    /// as columns (as truth.json holds them).
    #[getter]
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(t) = &self.truth else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("x_m", t.poses.iter().map(|p| p.x_m).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("map_positions_m", t.map.positions_m.clone().into_pyarray(py))?;
        d.set_item("map_lateral_lengths_m", t.map.lateral_lengths_m.clone().into_pyarray(py))?;
        d.set_item("minor_reflectors_m", t.minor_reflectors_m.clone().into_pyarray(py))?;
        let poses = PyList::empty(py);
        for p in &t.poses {
            poses.append(arrival_columns(py, &p.arrivals)?)?;
        }
        d.set_item("arrivals", poses)?;
        Ok(Some(d))
    }

    /// Writes exactly what `echopipe simulate` writes (simulated surveys only).
    #[pyo3(signature = (dir, force = false))]
    fn save(&self, py: Python<'_>, dir: PathBuf, force: bool) -> PyResult<()> {
        let s =
            self.simulated.as_ref().ok_or_else(|| value_error("only a simulated survey can be saved; a loaded one is already on disk"))?;
        py.allow_threads(|| s.write(&dir, WriteOptions { force, ..WriteOptions::default() })).map_err(sim_error)
    }
}

/// The layout's `[survey]` table with `overrides` (Python keywords) on top, checked as the CLI
/// checks a survey file: an unknown key is a `TypeError` naming it.
fn survey_settings(sc: &Scenario, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<SurveySettings> {
    let mut table = toml::Table::try_from(&sc.survey).map_err(|e| PyValueError::new_err(format!("the layout's [survey]: {e}")))?;
    if let Some(kw) = overrides {
        for (k, v) in kw.iter() {
            let key: String = k.extract()?;
            let value = if let Ok(b) = v.extract::<bool>() {
                toml::Value::Boolean(b)
            } else if let Ok(i) = v.extract::<i64>() {
                toml::Value::Integer(i)
            } else if let Ok(f) = v.extract::<f64>() {
                toml::Value::Float(f)
            } else if let Ok(s) = v.extract::<String>() {
                toml::Value::String(s)
            } else {
                return Err(PyTypeError::new_err(format!("setting {key}: expected a number, a bool or a string")));
            };
            table.insert(key, value);
        }
    }
    SurveySettings::from_table(Some(&table), "simulate()").map_err(|e| {
        let msg = e.to_string();
        if msg.contains("unknown field") { PyTypeError::new_err(msg) } else { value_error(msg) }
    })
}

/// Simulates a survey of the layout's default route, as `echopipe simulate` does.
#[pyfunction]
#[pyo3(signature = (net, **settings))]
fn simulate(py: Python<'_>, net: &NativeNetwork, settings: Option<&Bound<'_, PyDict>>) -> PyResult<NativeSurvey> {
    let s = survey_settings(&net.sc, settings)?;
    let route = net.sc.network.default_route().map_err(sim_error)?;
    let synthesis = net.sc.synthesis.clone();
    let survey = py.allow_threads(|| simulate_survey(&net.sc.network, route, synthesis, &s, &|_| {})).map_err(sim_error)?;
    Ok(NativeSurvey { loaded: survey.loaded(), truth: Some(survey.truth.clone()), simulated: Some(survey) })
}

/// Reads a survey folder (survey.toml, the chirp and the recordings; truth.json if present).
#[pyfunction]
fn load_survey(py: Python<'_>, dir: PathBuf) -> PyResult<NativeSurvey> {
    py.allow_threads(|| {
        let loaded = localize::sensing::load_survey(&dir)?;
        let truth_file = dir.join("truth.json");
        let truth = truth_file.exists().then(|| Truth::from_file_for(&truth_file, &loaded.survey)).transpose()?;
        Ok(NativeSurvey { loaded, truth, simulated: None })
    })
    .map_err(localize_error)
}

/// A survey of recordings a user made: `recordings` (poses × samples, full scale ±1), the
/// emitted `chirp`, and what the robot knows. Checked as survey.toml is.
#[pyfunction]
#[pyo3(signature = (recordings, chirp, sample_rate_hz, odometry_m, route_length_m, sigma_u_m, sigma_z_m = None, start_position_m = 0.0, end_position_m = None, speed_of_sound_mps = None, pipe_diameter_m = None))]
#[allow(clippy::too_many_arguments)]
fn survey_from_arrays(
    recordings: numpy::PyReadonlyArray2<'_, f64>,
    chirp: numpy::PyReadonlyArray1<'_, f64>,
    sample_rate_hz: u32,
    odometry_m: Vec<f64>,
    route_length_m: f64,
    sigma_u_m: f64,
    sigma_z_m: Option<f64>,
    start_position_m: f64,
    end_position_m: Option<f64>,
    speed_of_sound_mps: Option<f64>,
    pipe_diameter_m: Option<f64>,
) -> PyResult<NativeSurvey> {
    // Unset, the library's defaults: the survey's σz, the paper's speed of sound.
    let sigma_z_m = sigma_z_m.unwrap_or(sim::robot::settings::SurveySettings::default().sigma_z_m);
    let speed_of_sound_mps = speed_of_sound_mps.unwrap_or(sim::network::medium::DEFAULT_SPEED_OF_SOUND_MPS);
    let rows = recordings.as_array();
    if odometry_m.len() != rows.nrows() {
        return Err(value_error(format!(
            "odometry_m has {} steps for {} recordings (one per recording, 0 for the first)",
            odometry_m.len(),
            rows.nrows()
        )));
    }
    let names: Vec<String> = (0..rows.nrows()).map(|i| format!("rec_{i:04}.wav")).collect();
    let recordings: Vec<(String, Vec<f64>)> = names.iter().cloned().zip(rows.outer_iter().map(|r| r.to_vec())).collect();
    let chirp = chirp.as_array().to_vec();
    for (name, x) in std::iter::once(("chirp", &chirp)).chain(recordings.iter().map(|(n, x)| (n.as_str(), x))) {
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(value_error(format!("{name}: sample {i} is not a finite number (NaN or infinity)")));
        }
    }
    let survey = localize::dataset::survey::Survey {
        sample_rate_hz,
        speed_of_sound_mps,
        chirp_file: "chirp.wav".to_string(),
        sigma_u_m,
        sigma_z_m,
        start_position_m,
        end_position_m,
        route_length_m,
        sensing_range_m: None,
        pipe_diameter_m,
        seed: None,
        chirp: None,
        measurement_level: false,
        recordings: names
            .iter()
            .zip(&odometry_m)
            .map(|(n, &o)| localize::dataset::survey::RecordingEntry { file: n.clone(), odometry_m: o })
            .collect(),
    };
    survey.check().map_err(value_error)?;
    Ok(NativeSurvey { loaded: LoadedSurvey { survey, chirp, recordings }, truth: None, simulated: None })
}

/// Front-end settings: the defaults with `overrides` (Python keywords) on top; an unknown
/// keyword is a `TypeError` naming it. The front end checks the values when it is built.
fn front_end_settings(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<FrontEndSettings> {
    let mut s = FrontEndSettings::default();
    let Some(kw) = overrides else { return Ok(s) };
    for (k, v) in kw.iter() {
        let key: String = k.extract()?;
        match key.as_str() {
            "threshold" => s.threshold = v.extract()?,
            "min_separation_m" => s.min_separation_m = v.extract()?,
            "prominence" => s.prominence = v.extract()?,
            "noise_factor" => s.noise_factor = v.extract()?,
            "blank_m" => s.blank_m = v.extract()?,
            "max_range_m" => s.max_range_m = v.extract()?,
            "lambda" => s.lambda = v.extract()?,
            "band_hz" => s.band_hz = v.extract()?,
            "band_order" => s.band_order = v.extract()?,
            "envelope" => {
                s.envelope = match v.extract::<String>()?.as_str() {
                    "rms" => localize::sensing::EnvelopeKind::Rms,
                    "hilbert" => localize::sensing::EnvelopeKind::Hilbert,
                    other => return Err(value_error(format!("envelope must be \"rms\" or \"hilbert\", got {other:?}"))),
                }
            }
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "detect() got an unexpected keyword {key:?} (front-end settings: threshold, min_separation_m, prominence, noise_factor, blank_m, max_range_m, lambda, band_hz, band_order, envelope)"
                )));
            }
        }
    }
    Ok(s)
}

/// The front end, as `echopipe detect` (its settings as keywords): per recording (distances,
/// amplitudes).
#[pyfunction]
#[pyo3(signature = (survey, **settings))]
fn detect<'py>(py: Python<'py>, survey: &NativeSurvey, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Bound<'py, PyList>> {
    let settings = front_end_settings(settings)?;
    let settings = settings.check().map_err(localize_error)?;
    let (echoes, _) = py.allow_threads(|| localize::sensing::detect(&survey.loaded, settings)).map_err(localize_error)?;
    let out = PyList::empty(py);
    for r in echoes.recordings {
        out.append((r.distances_m.into_pyarray(py), r.amplitudes.into_pyarray(py)))?;
    }
    Ok(out)
}

/// Localizes as `echopipe localize`: (x, σ, each pose's probability to lie more than 0.5 m
/// off, features as (kind, x, l, probability) tuples, warnings, metrics or None).
#[pyfunction(name = "localize")]
#[pyo3(signature = (survey, echoes, algorithm = "echo-slam", priors = "start"))]
#[allow(clippy::type_complexity)]
fn localize_survey<'py>(
    py: Python<'py>,
    survey: &NativeSurvey,
    echoes: Vec<(Vec<f64>, Vec<f64>)>,
    algorithm: &str,
    priors: &str,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Vec<(String, f64, f64, f64)>,
    Vec<String>,
    Option<Bound<'py, PyDict>>,
)> {
    let algorithm = Algorithm::from_name(algorithm).ok_or_else(|| {
        let names: Vec<&str> = Algorithm::ALL.iter().map(|a| a.name()).collect();
        value_error(format!("algorithm must be one of {}, got {algorithm:?}", names.join(", ")))
    })?;
    let priors = match priors {
        "start" => Priors::Start,
        "start_and_end" => Priors::StartAndEnd,
        other => return Err(value_error(format!("priors must be \"start\" or \"start_and_end\", got {other:?}"))),
    };
    if echoes.len() != survey.loaded.recordings.len() {
        return Err(value_error(format!("{} echo sets for {} recordings", echoes.len(), survey.loaded.recordings.len())));
    }
    let echoes = Echoes {
        speed_of_sound_mps: survey.loaded.survey.speed_of_sound_mps,
        recordings: survey
            .loaded
            .recordings
            .iter()
            .zip(echoes)
            .map(|((file, _), (d, a))| {
                let (distances_m, amplitudes) = localize::dataset::echoes::merge_close_echoes(&d, &a);
                RecordingEchoes { file: file.clone(), distances_m, amplitudes }
            })
            .collect(),
    };
    let truth = survey.truth.as_ref();
    let est = py
        .allow_threads(|| {
            let input = Input::from_dataset(&survey.loaded.survey, &echoes, priors)?;
            let lc = truth.map(|t| LoopClosureTruth {
                positions_m: t.poses.iter().map(|p| p.x_m).collect(),
                features_m: t.map.positions_m.clone(),
                range_m: DEFAULT_RECOGNITION_RANGE_M,
            });
            Localizer::default().localize(&input, algorithm, lc.as_ref())
        })
        .map_err(localize_error)?;
    let m = match truth {
        Some(t) => {
            let m = metrics(&est.x, &t.poses.iter().map(|p| p.x_m).collect::<Vec<_>>());
            let d = PyDict::new(py);
            d.set_item("error_rate", m.error_rate)?;
            d.set_item("median_error_m", m.median_error_m)?;
            d.set_item("mean_error_m", m.mean_error_m)?;
            d.set_item("max_error_m", m.max_error_m)?;
            Some(d)
        }
        None => None,
    };
    let features = est.features.iter().map(|f| (format!("{:?}", f.kind).to_lowercase(), f.x_m, f.l_m, f.probability)).collect();
    let warnings = est.warnings.iter().map(|w| w.to_string()).collect();
    Ok((est.x.into_pyarray(py), est.sigma.into_pyarray(py), est.off_probability.into_pyarray(py), features, warnings, m))
}

/// The paper's evaluation on the measurement-level simulator, as `echopipe sweep`: the rows of
/// sweep.csv as CSV text.
#[pyfunction]
#[pyo3(signature = (figure, net, trials = None, seed = 1))]
fn sweep(py: Python<'_>, figure: &str, net: &NativeNetwork, trials: Option<u64>, seed: u64) -> PyResult<String> {
    use evaluation::sweep::{FIGURES, default_trials, figure_settings, run_sweep};
    let settings =
        figure_settings(figure).ok_or_else(|| value_error(format!("figure must be one of {}, got {figure:?}", FIGURES.join(", "))))?;
    let trials = trials.unwrap_or_else(|| default_trials(figure));
    if !(1..=100_000).contains(&trials) {
        return Err(value_error(format!("trials must lie in 1..=100000, got {trials}")));
    }
    let route = net.sc.network.default_route().map_err(sim_error)?;
    let m = route.map(&net.sc.network);
    let map = m.pipe_map();
    let rows = py
        .allow_threads(|| {
            run_sweep(&settings, &map, route.length_m, &net.sc.network.limits, seed, trials, evaluation::shard::Shard::WHOLE, &|| {})
        })
        .map_err(sim_error)?;
    evaluation::table::to_csv(&rows).map_err(value_error)
}

/// The end-to-end benchmark on layout files, as `echopipe bench FILES --seeds N --sigma-u …
/// --priors …`: the rows of bench.csv as CSV text.
#[pyfunction(name = "bench")]
#[pyo3(signature = (layouts, seeds = 10, first_seed = 1, sigma_u_m = vec![0.1, 0.5, 1.0], priors = "both"))]
fn bench_layouts(
    py: Python<'_>,
    layouts: Vec<PathBuf>,
    seeds: u64,
    first_seed: u64,
    sigma_u_m: Vec<f64>,
    priors: &str,
) -> PyResult<String> {
    use evaluation::bench::{BenchSettings, LayoutSource};
    let priors = match priors {
        "x0" => vec![Priors::Start],
        "ends" => vec![Priors::StartAndEnd],
        "both" => Priors::ALL.to_vec(),
        other => return Err(value_error(format!("priors must be \"x0\", \"ends\" or \"both\", got {other:?}"))),
    };
    let bench = BenchSettings {
        layouts: LayoutSource::Files(layouts),
        seeds,
        first_seed,
        sigma_u_m,
        snr_db: vec![None],
        method: None,
        sensor_radius_ratio: None,
        priors,
        algorithms: Algorithm::ALL.to_vec(),
    }
    .check()
    .map_err(value_error)?;
    let rows: Vec<_> = py.allow_threads(|| {
        let layouts = bench.layouts();
        bench.run(&layouts, evaluation::shard::Shard::WHOLE, false, &|_| {}).into_iter().flat_map(|o| o.rows).collect()
    });
    evaluation::table::to_csv(&rows).map_err(value_error)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeNetwork>()?;
    m.add_class::<NativeSurvey>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(load_survey, m)?)?;
    m.add_function(wrap_pyfunction!(survey_from_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(bench_layouts, m)?)?;
    m.add_function(wrap_pyfunction!(detect, m)?)?;
    m.add_function(wrap_pyfunction!(localize_survey, m)?)?;
    Ok(())
}
