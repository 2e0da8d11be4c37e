//! The criterion settings every bench shares.

use std::time::Duration;

use criterion::Criterion;

/// Short runs (the machine has two cores shared with builds): 1 s warm-up,
/// 3 s of measurement, 50 samples. The command line overrides them.
pub fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(50)
        .configure_from_args()
}
