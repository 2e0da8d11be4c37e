//! Closed-loop runs: `_simulate` and `_simulate_batch`, each returning its
//! recording as a dict of arrays that `safb.simulate` and
//! `safb.simulate_batch` make a `SimulationResult` or a `BatchResult` of
//! (`python/safb/_results.py`); one job per module.
//!
//! A run of N ticks records rows k = 0, every, 2·every, … and always the
//! final row k = N, each row as in the core's `ClosedLoop::run` (and the
//! reproduction CSV): t_k, x_k, the applied inputs Ū_k, Ωr_k, the
//! controller's estimates (named by its `estimate_names`: 10 for the
//! paper law, 13 for the tracking law), the unshaped reference position
//! (tracking law only) and whether the rotors clipped. Any law runs
//! (`Scenario::simulation`). Rows are written straight into preallocated
//! buffers with the GIL released; the batch runs on rayon. The arrays are
//! time-major: row r of a run is tick `k[r]`.
//!
//! Interrupts: `simulate` re-attaches every `CHECK_EVERY` ticks to run
//! Python's signal handlers (`Python::check_signals`); a batch's calling
//! thread checks them every 5 ms while the runs go on, and stops every
//! run through a shared flag. Either way the handler's exception
//! (`KeyboardInterrupt`) is raised within milliseconds and nothing is
//! returned. A recording over `max_values` values is refused before
//! anything is allocated.
//!
//! | module | job |
//! |---|---|
//! | `layout` | which ticks a run records, a row's width, the cap on a recording's size |
//! | `buffers` | the zeroed recording, allocated fallibly |
//! | `sink` | one run's rows, written straight into its slices of the buffers |
//! | `run` | a scenario's closed loop run through the core; interrupts and failures |
//! | `single` | [`simulate`]: one run |
//! | [`batch`] | M runs in parallel: the arguments broadcast, the pool, the interrupt watch |
//! | `results` | a recording as the dict of a result's fields |
//! | `csv` | a run's rows as CSV text (`_csv`, `SimulationResult.to_csv`) |

pub mod batch;
mod buffers;
mod csv;
mod layout;
mod results;
mod run;
mod single;
mod sink;

pub use batch::simulate_batch;
pub use csv::csv_text;
pub use single::simulate;

/// Widths of a row's blocks (the estimates' is the controller's): x.
const NX: usize = 12;
/// U.
const NU: usize = 4;
/// The reference position.
const NR: usize = 3;
/// The quaternion's width (w, x, y, z).
const NQ: usize = 4;
/// The body rates' width (p, q, r).
const NW: usize = 3;
/// The attitude set-point's width (φ_d, θ_d, ψ_d).
const NA: usize = 3;
/// The saturation flags' width (thrust, roll, pitch, yaw).
const NS: usize = 4;

/// How many ticks a run goes between checks for an interrupt (Ctrl-C):
/// a few milliseconds of work for any law.
const CHECK_EVERY: usize = 4096;
