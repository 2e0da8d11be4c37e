//! The studies of MODEL.md §8 from Rust: S1–S5 and S3b for the tracking
//! law, the PID and the paper's law, then the S6 Monte Carlo, one line each
//! (`safb study` in Python writes the tables, JSON, CSVs and plots).
//!
//! ```text
//! cargo run --release -p safb-core --example study [-- S2 S6]   # S5=60 shortens S5 [s]
//! ```
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]
use safb_core::study;
use safb_core::Law;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let s5: f64 = std::env::var("S5").ok().and_then(|v| v.parse().ok()).unwrap_or(600.0);
    for case in study::CASES {
        if !args.is_empty() && !args.iter().any(|a| a == case) {
            continue;
        }
        for law in [Law::Tracking, Law::Pid, Law::Paper] {
            let s = study::scenario(case, law, s5).unwrap();
            let out = s.run(|_| {}).unwrap();
            let m = out.metrics;
            println!(
                "{case:4} {:8} rms {:6.2} cm max {:6.2} late {:5.2} | last z {:+.4} x {:+.4} cm | os x {:5.2}% z {:5.2}% | 5cm {:5.2}s 2% {:5.2}s | minz {:.3} tilt {:4.1} | att eff {:8.3} | exc {:.4} ({:?}) bound {} | sat {:.4} | fin {} {:?}",
                law.name(),
                100.0 * m.position_rms, 100.0 * m.position_max, 100.0 * m.position_rms_late,
                100.0 * m.last_window_mean[2], 100.0 * m.last_window_mean[0],
                m.overshoot_percent[0], m.overshoot_percent[2], m.settling_time_band, m.settling_time_fraction,
                m.min_altitude, m.max_tilt.to_degrees(), m.attitude_effort, m.estimate_excursion, m.estimate_excursion_index, m.bound_hits, m.saturated_fraction, m.finite, out.stopped.map(|e| e.to_string())
            );
        }
    }
    if args.is_empty() || args.iter().any(|a| a == "S6") {
        for law in [Law::Tracking, Law::Pid] {
            let t0 = std::time::Instant::now();
            let runs = study::monte_carlo(law, 1000, 6);
            let mut ok = 0;
            let mut errs = vec![];
            for s in &runs {
                let m = s.run(|_| {}).unwrap().metrics;
                if study::success(&m) {
                    ok += 1;
                }
                errs.push(m.position_mean_late);
            }
            errs.sort_by(|a, b| a.partial_cmp(b).unwrap());
            println!(
                "S6 {:8} success {ok}/1000 wilson {:.4} median err 8-10 {:.3} cm  ({:.2} s)",
                law.name(),
                study::wilson_lower(ok, 1000),
                100.0 * errs[500],
                t0.elapsed().as_secs_f64()
            );
        }
    }
}
