//! The recorded-run CSV format, shared by the `reproduce` example and the
//! Python package so that both write the same bytes.
//!
//! ```text
//! t,x1,…,x12,U1,…,U4,phi1,…,phi10
//! ```
//!
//! then one row per recorded tick: t_k, the state x_k in the paper's order,
//! the applied inputs Ū_k and the estimates φ̂_k, each value in Rust's
//! shortest round-trip form (`{:?}`: `0.1`, `1e-20`).

use core::fmt::{self, Write};

use crate::sim::Tick;
use crate::Real;

/// The header line (without the newline).
pub const CSV_HEADER: &str = "t,x1,x2,x3,x4,x5,x6,x7,x8,x9,x10,x11,x12,U1,U2,U3,U4,\
phi1,phi2,phi3,phi4,phi5,phi6,phi7,phi8,phi9,phi10";

/// Writes one row, `t` then the 26 `values` (x1…x12, U1…U4, φ̂1…φ̂10), and a newline.
///
/// ```
/// let mut line = String::new();
/// safb_core::write_csv_row(&mut line, 0.5, [1.0, 1e-20]).unwrap();
/// assert_eq!(line, "0.5,1.0,1e-20\n");
/// ```
pub fn write_csv_row<T, W>(out: &mut W, t: T, values: impl IntoIterator<Item = T>) -> fmt::Result
where
    T: Real,
    W: Write,
{
    write!(out, "{t:?}")?;
    for v in values {
        write!(out, ",{v:?}")?;
    }
    out.write_char('\n')
}

impl<T: Real, E: AsRef<[T]>> Tick<T, E> {
    /// Writes the tick as a CSV row (see [`CSV_HEADER`]).
    pub fn write_csv_row<W: Write>(&self, out: &mut W) -> fmt::Result {
        let values = self
            .state
            .to_paper_array()
            .into_iter()
            .chain(self.input.to_array())
            .chain(self.estimates.as_ref().iter().copied());
        write_csv_row(out, self.time, values)
    }
}
