//! `armctl.scan(config, ...)`: the servos on a config's port (or another,
//! or the simulated chain), each family asked in its own protocol at its
//! rates: the library's sweep (`servo::sweep`), as `armctl scan` does it.

use crate::arm::config_of;
use crate::errors;
use crate::open_arm::where_of;
use armctl::connection::{open_with, Memory};
use armctl::servo::sweep::{check_ids, check_rates, families_named, rates_for, sweep, Sweep};
use armctl::servo::Protocol;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;

/// `ids` as servo ids every family of `families` has (none, or one past
/// a family's, is a `ValueError`, as the command line refuses them).
fn ids_of(ids: &[i64], families: &[Protocol]) -> PyResult<Vec<u8>> {
    if ids.is_empty() {
        return Err(PyValueError::new_err(
            "ids: give at least one id (or None for all)",
        ));
    }
    let ids: Vec<u8> = ids
        .iter()
        .map(|&id| {
            u8::try_from(id)
                .map_err(|_| PyValueError::new_err(format!("ids: {id} is not a servo id")))
        })
        .collect::<PyResult<_>>()?;
    check_ids(&ids, families).map_err(|e| PyValueError::new_err(format!("ids: {e}")))?;
    Ok(ids)
}

/// Refuses a rate none of `families` has, and an empty list.
fn refuse_unknown_rates(rates: &[u32], families: &[Protocol]) -> PyResult<()> {
    if rates.is_empty() {
        return Err(PyValueError::new_err(
            "baud: give at least one rate (or \"all\", or None for the config's)",
        ));
    }
    check_rates(rates, families).map_err(|e| PyValueError::new_err(format!("baud: {e}")))
}

/// The servos there: ``{"servos": [{"id", "model_number", "model",
/// "firmware", "baud", "family"}, ...], "unreadable": [{"family", "baud",
/// "id", "error"}, ...]}``, as `armctl scan --json` prints them. `port`
/// overrides the config's; `dry_run` asks the simulated chain; `family`
/// is the config's, `"dynamixel"`, `"feetech"` or `"all"`; `baud` the
/// config's rate (where the family has it, else all of its rates), a list
/// of rates, or `"all"`; `ids` pings those ids one at a time (else the
/// family's own way: a broadcast ping where it has one).
#[pyfunction]
#[pyo3(signature = (config, *, port=None, dry_run=false, family=None, baud=None, ids=None))]
pub(crate) fn scan<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    port: Option<PathBuf>,
    dry_run: bool,
    family: Option<String>,
    baud: Option<&Bound<'py, PyAny>>,
    ids: Option<Vec<i64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let config = config_of(py, config)?;
    let families = families_named(family.as_deref(), config.bus.family)
        .map_err(|e| PyValueError::new_err(format!("family {e}")))?;
    let ids = ids.map(|ids| ids_of(&ids, &families)).transpose()?;
    let asked: Option<Vec<u32>> = match baud {
        None => None,
        Some(b) if b.extract::<String>().is_ok_and(|s| s == "all") => None,
        Some(b) => Some(
            b.extract()
                .map_err(|_| PyValueError::new_err("baud is a list of rates or \"all\""))?,
        ),
    };
    if let Some(rates) = &asked {
        refuse_unknown_rates(rates, &families)?;
    }
    let all = baud.is_some() && asked.is_none();
    let plan: Vec<(Protocol, Vec<u32>)> = families
        .iter()
        .map(|&f| {
            let rates = if all {
                f.bauds().to_vec()
            } else {
                rates_for(f, asked.as_deref(), config.bus.baud)
            };
            (f, rates)
        })
        .collect();
    let at = where_of(dry_run, port)?;
    let memory = Memory::in_state_dir(false);
    let attempts = config.bus.retries + 1;
    let swept = py.detach(|| {
        let mut connection = open_with(&config, &at, None, &memory).map_err(Err)?;
        let never = std::sync::atomic::AtomicBool::new(false);
        sweep(
            &mut connection.bus,
            &plan,
            ids.as_deref(),
            attempts,
            &never,
            |_| {},
        )
        .map_err(Ok)
    });
    let swept = match swept {
        Ok(s) => s,
        Err(Err(e)) => return Err(errors::open_error(py, &e)),
        Err(Ok(e)) => return Err(errors::BusError::new_err(e.to_string())),
    };
    dict_of(py, &swept)
}

/// A sweep as `armctl scan --json` says it.
fn dict_of<'py>(py: Python<'py>, swept: &Sweep) -> PyResult<Bound<'py, PyDict>> {
    let servos = PyList::empty(py);
    for f in &swept.found {
        let d = PyDict::new(py);
        d.set_item("id", f.id)?;
        d.set_item("model_number", f.model_number)?;
        d.set_item("model", &f.model)?;
        d.set_item("firmware", f.firmware)?;
        d.set_item("baud", f.baud)?;
        d.set_item("family", f.family.name())?;
        servos.append(d)?;
    }
    let unreadable = PyList::empty(py);
    for u in &swept.unreadable {
        let d = PyDict::new(py);
        d.set_item("family", u.family.name())?;
        d.set_item("baud", u.baud)?;
        d.set_item("id", u.id)?;
        d.set_item("error", &u.error)?;
        unreadable.append(d)?;
    }
    let out = PyDict::new(py);
    out.set_item("servos", servos)?;
    out.set_item("unreadable", unreadable)?;
    Ok(out)
}
