//! The compiled half of the `rademacher` Python package: a command line in, the CLI's record
//! out, with the interpreter released while the crate works and Ctrl-C honoured. The Python
//! half (`rademacher/__init__.py`) turns keyword arguments into that command line and the
//! record into dicts and numpy arrays.

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use rademacher::cli::{record, CliError};
use std::sync::mpsc;
use std::time::Duration;

/// How often a waiting call looks for Ctrl-C.
const POLL: Duration = Duration::from_millis(50);

/// Run the command line `args` (no program name) and return what it prints with `--json -`,
/// as text. The crate works on a thread of its own while this one waits with the interpreter
/// released; every 50 ms it takes the interpreter back to run Python's signal handlers, and on
/// Ctrl-C it asks the run to stop (the crate checks between units and real steps), waits for it
/// at most half a second, and raises `KeyboardInterrupt`.
#[pyfunction]
fn run_cli(py: Python<'_>, args: Vec<String>) -> PyResult<String> {
    rademacher::limits::clear_interrupt();
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("rademacher".into())
        .spawn(move || {
            let out = std::panic::catch_unwind(|| record(&args));
            let _ = tx.send(out);
        })
        .map_err(|e| PyRuntimeError::new_err(format!("could not start the run: {e}")))?;
    let mut rx = rx;
    let done = loop {
        // A receiver may move between threads but not be shared, so it goes in and comes back.
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(r) => break r,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    rademacher::limits::request_interrupt();
                    let _ = py.detach(move || rx.recv_timeout(Duration::from_millis(500)));
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "the run's thread ended without a result",
                ))
            }
        }
    };
    match done {
        Err(_) => Err(PyRuntimeError::new_err(
            "the run panicked (a bug: please report it with the arguments)",
        )),
        Ok(Ok(bytes)) => {
            String::from_utf8(bytes).map_err(|_| PyRuntimeError::new_err("the record is not UTF-8"))
        }
        Ok(Err(e)) => Err(match e {
            CliError::UnknownArgument(m) => PyTypeError::new_err(m),
            CliError::Usage(m) | CliError::Run(m) => PyValueError::new_err(m),
            CliError::Interrupted(m) => PyKeyboardInterrupt::new_err(m),
        }),
    }
}

/// Check a tabular model given as JSON text (the `--model` layout), raising `ValueError` with
/// the message the CLI gives for the same arrays.
#[pyfunction]
fn check_model(json: &str) -> PyResult<(usize, usize)> {
    let spec: rademacher::domains::tabular::TabularSpec = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("invalid --model-json: {e}")))?;
    spec.check()
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The crate version every record carries.
#[pyfunction]
fn crate_version() -> &'static str {
    rademacher::CRATE_VERSION
}

/// The compiled module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_cli, m)?)?;
    m.add_function(wrap_pyfunction!(check_model, m)?)?;
    m.add_function(wrap_pyfunction!(crate_version, m)?)?;
    Ok(())
}
