//! Thin PyO3 bindings: convert arguments, release the GIL around Rust work, map errors to
//! `ValueError`. No physics here. Each model registers its own functions from its own file.

use pyo3::prelude::*;

mod convert;
mod core_api;
mod gas;
mod jet;
mod predict;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    core_api::register(m)?;
    gas::register(m)?;
    jet::register(m)?;
    predict::register(m)?;
    Ok(())
}
