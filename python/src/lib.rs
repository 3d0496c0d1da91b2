//! `import armctl`: the armctl library from Python. Angles are degrees and
//! lengths metres, as in the config files and on the command line; batches
//! are numpy arrays. Everything that moves an arm goes through the
//! library's safe path, and every solve, wait and bus transfer runs with
//! the GIL released.

mod arm;
mod batch;
mod calibrate;
mod calibration_import;
mod config;
mod convert;
mod errors;
mod lock;
mod loops;
mod moves;
mod open_arm;
mod results;
mod scan;
mod sim;
mod solutions;

use pyo3::prelude::*;

#[pymodule]
fn _armctl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<config::Config>()?;
    m.add_class::<solutions::Dof>()?;
    m.add_class::<solutions::Fk>()?;
    m.add_class::<solutions::Solution>()?;
    m.add_class::<solutions::Solutions>()?;
    m.add_class::<arm::Arm>()?;
    m.add_class::<results::ServoStatus>()?;
    m.add_class::<results::Move>()?;
    m.add_class::<sim::Sim>()?;
    m.add_function(wrap_pyfunction!(loops::teleop, m)?)?;
    m.add_function(wrap_pyfunction!(loops::record, m)?)?;
    m.add_function(wrap_pyfunction!(loops::replay, m)?)?;
    m.add_function(wrap_pyfunction!(scan::scan, m)?)?;
    errors::add_to(m)?;
    Ok(())
}
