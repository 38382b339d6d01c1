//! `railrough._native`: the compiled part of the `railrough` Python package.
//!
//! A thin face over the `railrough` library. Arrays and options go in, the library's reports
//! come out as the JSON that `railrough <command> --json` prints (the pure-Python package
//! wraps that JSON in result objects with `to_dict()`, `bands()` and pickling). The rules
//! every function here keeps:
//!
//! - numpy arrays are read in place (contiguous float64, which the Python layer makes sure
//!   of) and the computation runs with the GIL released;
//! - options arrive as a JSON object whose keys are the CLI's long options in snake_case and
//!   go through serde into the library's `*Options` structs, so an unknown or mistyped option
//!   is an error naming it;
//! - bad input is `railrough.InputError` (a `ValueError`) with the library's message, which is
//!   the message the CLI prints; any other failure is `RuntimeError`, and a panic inside the
//!   library is caught and reported as `RuntimeError`, never a crash of the interpreter.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString, PyTuple};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{Map, Value};

create_exception!(
    railrough,
    InputError,
    PyValueError,
    "Bad input: an unreadable or invalid recording, model or option, arrays of wrong or \
     mismatched lengths, a recording too short for one section. The message is the one the \
     railrough command-line tool prints for the same input."
);

/// Whether a library error is the caller's bad input. Besides the library's own rule, a file
/// that is not there, or that the user may not read, is a bad argument of the call (the CLI
/// exits with its input-error status for it too); other operating-system errors are not.
fn is_input(error: &railrough::Error) -> bool {
    use std::io::ErrorKind;
    let named_a_bad_path = |cause: &std::io::Error| {
        matches!(
            cause.kind(),
            ErrorKind::NotFound | ErrorKind::PermissionDenied | ErrorKind::IsADirectory
        )
    };
    match error {
        railrough::Error::System { cause, .. } => named_a_bad_path(cause),
        railrough::Error::Io {
            cause: railrough_io::IoError::Read { source, .. },
            ..
        } => named_a_bad_path(source),
        other => other.is_input(),
    }
}

/// A library error as the Python exception the package documents.
fn library_error(error: railrough::Error) -> PyErr {
    let message = error.to_string();
    if is_input(&error) {
        InputError::new_err(message)
    } else {
        PyRuntimeError::new_err(message)
    }
}

/// Runs `job` with the GIL released, turning its error into a Python exception and a panic
/// into `RuntimeError`.
fn run<T, F>(py: Python<'_>, job: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> Result<T, railrough::Error> + Send,
{
    match py.detach(|| catch_unwind(AssertUnwindSafe(job))) {
        Ok(Ok(value)) => Ok(value),
        Ok(Err(error)) => Err(library_error(error)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown cause".to_string());
            Err(PyRuntimeError::new_err(format!(
                "internal error in railrough (please report it): {what}"
            )))
        }
    }
}

/// A report as compact JSON (the same document as the CLI's `--json`, without the
/// indentation).
fn report_json<R: Serialize>(report: &R) -> PyResult<String> {
    serde_json::to_string(report)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot write the report as JSON: {e}")))
}

// ---------------------------------------------------------------------------------------
// Options
// ---------------------------------------------------------------------------------------

/// The option names an options struct takes: the keys of its default serialised.
fn option_names<T: Serialize + Default>() -> Vec<String> {
    match serde_json::to_value(T::default()) {
        Ok(Value::Object(map)) => map.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// Parses the JSON object of keyword arguments into the options struct of `command`.
///
/// Each option is tried alone first, so that an error names the option at fault: an unknown
/// name lists the names `command` takes, a value of the wrong type says what was expected.
fn parse_options<T>(command: &str, json: &str) -> PyResult<T>
where
    T: DeserializeOwned + Serialize + Default,
{
    let map: Map<String, Value> = serde_json::from_str(json).map_err(|e| {
        InputError::new_err(format!("{command}: options are not a JSON object: {e}"))
    })?;
    let known = option_names::<T>();
    for (name, value) in &map {
        let mut alone = Map::new();
        alone.insert(name.clone(), value.clone());
        if let Err(e) = serde_json::from_value::<T>(Value::Object(alone)) {
            let message = e.to_string();
            return Err(InputError::new_err(
                if !known.contains(name) && message.starts_with("unknown field") {
                    format!(
                        "{command} has no option `{name}`; its options are: {}",
                        known.join(", ")
                    )
                } else {
                    format!("{command}: option `{name}` = {value}: {message}")
                },
            ));
        }
    }
    serde_json::from_value(Value::Object(map))
        .map_err(|e| InputError::new_err(format!("{command}: {e}")))
}

// ---------------------------------------------------------------------------------------
// Arrays
// ---------------------------------------------------------------------------------------

/// A 1-D float64 array as a slice, read in place (the Python layer passes contiguous arrays).
fn slice<'a>(name: &str, array: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    array.as_slice().map_err(|_| {
        InputError::new_err(format!(
            "`{name}` must be a contiguous one-dimensional float64 array"
        ))
    })
}

/// The in-memory recording of one call, checked for the lengths the library relies on.
struct Arrays<'a> {
    accel: &'a [f64],
    fs: Option<f64>,
    time: Option<&'a [f64]>,
    position: Option<&'a [f64]>,
    speed: Option<&'a [f64]>,
}

impl<'a> Arrays<'a> {
    fn new(
        accel: &'a PyReadonlyArray1<'_, f64>,
        fs: Option<f64>,
        time: Option<&'a PyReadonlyArray1<'_, f64>>,
        position: Option<&'a PyReadonlyArray1<'_, f64>>,
        speed: Option<&'a PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<Arrays<'a>> {
        let accel = slice("accel", accel)?;
        if accel.is_empty() {
            return Err(InputError::new_err(
                "`accel` is empty: the recording has no samples",
            ));
        }
        let same_length = |name: &str, array: Option<&'a PyReadonlyArray1<'_, f64>>| {
            array
                .map(|a| {
                    let s = slice(name, a)?;
                    if s.len() == accel.len() {
                        Ok(s)
                    } else {
                        Err(InputError::new_err(format!(
                            "`{name}` has {} samples but `accel` has {}; they must have one \
                             value per sample",
                            s.len(),
                            accel.len()
                        )))
                    }
                })
                .transpose()
        };
        Ok(Arrays {
            accel,
            fs,
            time: same_length("time", time)?,
            position: same_length("position", position)?,
            speed: same_length("speed", speed)?,
        })
    }

    fn samples(&self) -> railrough::Samples<'a> {
        railrough::Samples {
            accel_mps2: self.accel,
            time_s: self.time,
            sample_rate_hz: self.fs,
            position_m: self.position,
            speed_mps: self.speed,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Model
// ---------------------------------------------------------------------------------------

/// A model key's value: a number in SI units, or the name of the rail model.
enum KeyValue {
    Number(f64),
    Name(&'static str),
}

/// The model as the flat keys of a model file, in file order.
fn model_keys(model: &railrough::Model) -> Vec<(&'static str, &'static str, KeyValue)> {
    use KeyValue::{Name, Number};
    let v = &model.vehicle;
    let t = &model.track;
    let mut keys = vec![
        ("vehicle", "wheel_mass", Number(v.m_w)),
        ("vehicle", "bogie_mass", Number(v.m_b)),
        ("vehicle", "suspension_stiffness", Number(v.k1)),
        ("vehicle", "suspension_damping", Number(v.c1)),
        ("vehicle", "wheel_diameter", Number(v.wheel_diameter)),
        ("track", "model", Name(t.model.name())),
        ("track", "contact_stiffness", Number(t.k_h)),
        ("track", "rail_mass", Number(t.m_r)),
        ("track", "rail_bending_stiffness", Number(t.ei)),
    ];
    match (t.model.is_layered(), t.supports) {
        (true, Some(s)) => {
            if let Some(shear) = t.shear {
                keys.push(("track", "rail_shear_stiffness", Number(shear.kappa_ga)));
                keys.push(("track", "rail_rotary_inertia", Number(shear.rho_i)));
            }
            keys.extend([
                ("track", "sleeper_spacing", Number(s.spacing)),
                ("track", "pad_stiffness", Number(s.pad_stiffness)),
                ("track", "pad_damping", Number(s.pad_damping)),
                ("track", "sleeper_mass", Number(s.sleeper_mass)),
                ("track", "ballast_stiffness", Number(s.ballast_stiffness)),
                ("track", "ballast_damping", Number(s.ballast_damping)),
            ]);
        }
        _ => keys.extend([
            ("track", "foundation_stiffness", Number(t.k_f)),
            ("track", "foundation_damping", Number(t.c_f)),
        ]),
    }
    keys
}

/// A number as TOML and Python both read it back exactly: the shortest form that round-trips,
/// in exponent notation for large and small magnitudes (1.4e6 rather than 1400000.0), and
/// always with a decimal point or an exponent so that it stays a float.
fn float_text(x: f64) -> String {
    let magnitude = x.abs();
    if x.is_finite() && x != 0.0 && !(1e-3..1e5).contains(&magnitude) {
        return format!("{x:e}");
    }
    let text = format!("{x:?}");
    if text.contains(['.', 'e', 'E']) || !x.is_finite() {
        text
    } else {
        format!("{text}.0")
    }
}

/// One keyword argument of `Model(...)` as a JSON value for the library.
fn model_key_value(key: &str, value: &Bound<'_, PyAny>) -> PyResult<Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(value.extract::<bool>()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(Value::String(value.extract::<String>()?));
    }
    if value.hasattr("__index__")? {
        if let Ok(i) = value.extract::<i64>() {
            return Ok(Value::from(i));
        }
    }
    if let Ok(x) = value.extract::<f64>() {
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| {
                InputError::new_err(format!(
                    "model key `{key}` = {x}: it must be a finite number"
                ))
            });
    }
    let type_name = value.get_type().name()?.to_string();
    Err(InputError::new_err(format!(
        "model key `{key}` must be a number (or, for `model`, the name of the rail model), \
         found {type_name}"
    )))
}

/// Vehicle and track parameters (SI units): the `[vehicle]` and `[track]` tables of a model
/// file.
///
/// `Model(wheel_mass=600.0, bogie_mass=1000.0, ...)` takes the model file's keys as keyword
/// arguments (the table each belongs to is known from its name); `Model.from_toml(path)`
/// reads a model file (or the `[vehicle]` and `[track]` tables of a simulation file) and
/// `Model.from_toml_str(text)` parses model-file text. Unknown, missing and out-of-range
/// keys raise `InputError` naming the key. Models compare equal when all parameters are
/// equal, print as the keyword call that rebuilds them, and pickle.
#[pyclass(module = "railrough", name = "Model", frozen, eq)]
#[derive(Clone)]
struct PyModel {
    inner: railrough::Model,
    /// The model file it was read from, reported as `model.path` as the CLI reports its
    /// `--model` file.
    path: Option<PathBuf>,
}

/// Models are equal when their parameters are, wherever they were read from.
impl PartialEq for PyModel {
    fn eq(&self, other: &PyModel) -> bool {
        self.inner == other.inner
    }
}

#[pymethods]
impl PyModel {
    #[new]
    #[pyo3(signature = (**keys))]
    fn new(keys: Option<&Bound<'_, PyDict>>) -> PyResult<PyModel> {
        let mut map = Map::new();
        if let Some(keys) = keys {
            for (key, value) in keys.iter() {
                let key: String = key.extract()?;
                let value = model_key_value(&key, &value)?;
                map.insert(key, value);
            }
        }
        let inner = railrough::model_from_keys(&map).map_err(library_error)?;
        Ok(PyModel { inner, path: None })
    }

    /// Reads a model file (TOML with `[vehicle]` and `[track]` tables, SI units), or the
    /// model tables of a simulation file.
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<PyModel> {
        let inner = railrough::load_model(&path).map_err(library_error)?;
        Ok(PyModel {
            inner,
            path: Some(path),
        })
    }

    /// Parses model-file text (TOML with `[vehicle]` and `[track]` tables, SI units).
    /// `path` names the file the text came from, if any: reports name it as `model.path`
    /// (a Spark job ships a model file's text to its workers this way).
    #[staticmethod]
    #[pyo3(signature = (text, path=None))]
    fn from_toml_str(text: &str, path: Option<PathBuf>) -> PyResult<PyModel> {
        let inner = railrough::model_from_toml_str(text).map_err(library_error)?;
        Ok(PyModel { inner, path })
    }

    /// The model file this model was read from (None for a model from text or keys).
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.path.clone()
    }

    /// The model as model-file text; `Model.from_toml_str(m.to_toml()) == m`.
    fn to_toml(&self) -> String {
        let mut text = String::new();
        let mut table = "";
        for (t, key, value) in model_keys(&self.inner) {
            if t != table {
                if !table.is_empty() {
                    text.push('\n');
                }
                text.push_str(&format!("[{t}]\n"));
                table = t;
            }
            match value {
                KeyValue::Number(x) => text.push_str(&format!("{key} = {}\n", float_text(x))),
                KeyValue::Name(name) => text.push_str(&format!("{key} = \"{name}\"\n")),
            }
        }
        text
    }

    /// The model file's keys and values (numbers in SI units, `model` the rail model's
    /// name); `Model(**m.to_dict()) == m`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (_, key, value) in model_keys(&self.inner) {
            match value {
                KeyValue::Number(x) => dict.set_item(key, x)?,
                KeyValue::Name(name) => dict.set_item(key, name)?,
            }
        }
        Ok(dict)
    }

    fn __repr__(&self) -> String {
        let args: Vec<String> = model_keys(&self.inner)
            .into_iter()
            .map(|(_, key, value)| match value {
                KeyValue::Number(x) => format!("{key}={}", float_text(x)),
                KeyValue::Name(name) => format!("{key}='{name}'"),
            })
            .collect();
        format!("railrough.Model({})", args.join(", "))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let rebuild = py.import("railrough")?.getattr("_model_from_toml_str")?;
        let path = self.path.as_ref().map(|p| p.to_string_lossy().into_owned());
        let args = (self.to_toml(), path).into_pyobject(py)?;
        PyTuple::new(py, [rebuild, args.into_any()])
    }
}

// ---------------------------------------------------------------------------------------
// Analyses
// ---------------------------------------------------------------------------------------

/// A report that names the model file it was computed with, when there is one (as the
/// CLI reports its `--model` file).
trait NamesModel: Serialize + Send {
    fn naming_model(self, path: Option<PathBuf>) -> Self;
}

impl NamesModel for railrough::DeriveReport {
    fn naming_model(self, path: Option<PathBuf>) -> Self {
        match path {
            Some(p) => self.with_model_path(&p),
            None => self,
        }
    }
}

impl NamesModel for railrough::IdentifyReport {
    fn naming_model(self, path: Option<PathBuf>) -> Self {
        match path {
            Some(p) => self.with_model_path(&p),
            None => self,
        }
    }
}

/// The separation report does not name the model (the CLI's JSON has no model section).
impl NamesModel for railrough::SeparateReport {
    fn naming_model(self, _: Option<PathBuf>) -> Self {
        self
    }
}

/// One analysis on in-memory samples and on a recording file: the two functions
/// `$arrays` and `$file` of `railrough::`, with options `$options` parsed for `$command`,
/// each returning the report JSON.
macro_rules! analysis {
    ($arrays:ident, $file:ident, $command:literal, $options:ty, $what:literal) => {
        #[doc = concat!($what, " of in-memory samples (`railrough ", $command, "`); returns the report JSON.")]
        #[pyfunction]
        #[pyo3(signature = (model, options, accel, fs=None, time=None, position=None, speed=None))]
        fn $arrays(
            py: Python<'_>,
            model: &PyModel,
            options: &str,
            accel: PyReadonlyArray1<'_, f64>,
            fs: Option<f64>,
            time: Option<PyReadonlyArray1<'_, f64>>,
            position: Option<PyReadonlyArray1<'_, f64>>,
            speed: Option<PyReadonlyArray1<'_, f64>>,
        ) -> PyResult<String> {
            let options: $options = parse_options($command, options)?;
            let arrays =
                Arrays::new(&accel, fs, time.as_ref(), position.as_ref(), speed.as_ref())?;
            let (model, path) = (model.inner, model.path.clone());
            let report = run(py, || railrough::$arrays(&arrays.samples(), &model, &options))?;
            report_json(&report.naming_model(path))
        }

        #[doc = concat!($what, " of a recording file (`railrough ", $command, "`); returns the report JSON.")]
        #[pyfunction]
        fn $file(py: Python<'_>, model: &PyModel, options: &str, path: PathBuf) -> PyResult<String> {
            let options: $options = parse_options($command, options)?;
            let (model, model_path) = (model.inner, model.path.clone());
            let report = run(py, || railrough::$file(&path, &model, &options))?;
            report_json(&report.naming_model(model_path))
        }
    };
}

analysis!(
    derive,
    derive_file,
    "derive",
    railrough::DeriveOptions,
    "Roughness spectra"
);
analysis!(
    identify,
    identify_file,
    "identify",
    railrough::IdentifyOptions,
    "Track foundation per section"
);
analysis!(
    separate,
    separate_file,
    "separate",
    railrough::SeparateOptions,
    "Wheel and rail roughness"
);

/// A simulated recording (`railrough simulate`): a dict of float64 arrays `time_s` (s),
/// `position_m` (m) and `accel_mps2` (m/s^2).
#[pyfunction]
fn simulate_file<'py>(py: Python<'py>, config: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let recording = run(py, || railrough::simulate_file(&config))?;
    let dict = PyDict::new(py);
    dict.set_item("time_s", recording.time_s.into_pyarray(py))?;
    dict.set_item("position_m", recording.position_m.into_pyarray(py))?;
    dict.set_item("accel_mps2", recording.accel_mps2.into_pyarray(py))?;
    Ok(dict)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(derive, m)?)?;
    m.add_function(wrap_pyfunction!(derive_file, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(identify_file, m)?)?;
    m.add_function(wrap_pyfunction!(separate, m)?)?;
    m.add_function(wrap_pyfunction!(separate_file, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_file, m)?)?;
    Ok(())
}
