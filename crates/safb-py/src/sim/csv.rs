//! A run's rows as CSV text, in the core's row format.

use std::fmt::Write as _;

use numpy::ndarray::Array2;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use super::{NR, NU, NX};

/// The CSV text of a run's rows (`SimulationResult.to_csv`): the core's
/// row format ([`safb_core::write_csv_row`]); the header `t,x1…x12,U1…U4`,
/// the reference's columns if any, then the estimates' `names`.
#[pyfunction]
#[pyo3(name = "_csv")]
#[must_use]
pub fn csv_text(
    t: PyReadonlyArray1<'_, f64>,
    x: PyReadonlyArray2<'_, f64>,
    u: PyReadonlyArray2<'_, f64>,
    reference: Option<PyReadonlyArray2<'_, f64>>,
    estimates: PyReadonlyArray2<'_, f64>,
    names: Vec<String>,
) -> String {
    let (t, x, u, e) = (t.as_array(), x.as_array(), u.as_array(), estimates.as_array());
    let reference = reference.as_ref().map(PyReadonlyArray2::as_array);
    let nr = if reference.is_some() { NR } else { 0 };
    let mut s = String::with_capacity((t.len() + 1) * (1 + NX + NU + nr + names.len()) * 22);
    s.push('t');
    for i in 1..=NX {
        let _ = write!(s, ",x{i}");
    }
    for i in 1..=NU {
        let _ = write!(s, ",U{i}");
    }
    if reference.is_some() {
        s.push_str(",ref_x,ref_y,ref_z");
    }
    for n in &names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    let empty = Array2::<f64>::zeros((0, 0));
    let rf = reference.unwrap_or_else(|| empty.view());
    let mut rf_rows = rf.rows().into_iter();
    for (((t, x), u), e) in t.iter().zip(x.rows()).zip(u.rows()).zip(e.rows()) {
        let r = if nr > 0 { rf_rows.next() } else { None };
        let values = x.iter().chain(u.iter()).chain(r.into_iter().flatten()).chain(e.iter()).copied();
        let _ = safb_core::write_csv_row(&mut s, *t, values);
    }
    s
}
