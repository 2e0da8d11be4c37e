//! Reproduces the paper's figures 2–10: runs the nine scenarios, prints the
//! residual table and writes `OUTDIR/figNN.csv`.
//!
//! ```text
//! cargo run --release --example reproduce -- OUTDIR
//! ```
//!
//! CSV: a header `t,x1,…,x12,U1,…,U4,phi1,…,phi10`, then one row per tick
//! k = 0…N: t_k, the plant state x_k, the inputs Ū_k applied over the next
//! interval (after clipping) and the estimates φ̂_k that U_k was computed
//! with. The last row (k = N) holds the final state and what the law
//! computes from it (not applied).

use std::io::Write as _;
use std::path::PathBuf;

use safb_core::{PaperFigure, CSV_HEADER};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "figures".into()));
    std::fs::create_dir_all(&out)?;
    println!("| figure | initial condition | residual at 10 s [% of initial] | paper's claim [%] |");
    println!("|---|---|---|---|");
    for fig in PaperFigure::ALL {
        let scenario = fig.scenario::<f64>();
        let steps = scenario.steps()?;
        let mut sim = scenario.closed_loop()?;
        let path = out.join(format!("fig{:02}.csv", fig.figure));
        let mut file = std::io::BufWriter::new(std::fs::File::create(&path)?);
        writeln!(file, "{CSV_HEADER}")?;
        let (mut line, mut io_result, mut last) = (String::new(), Ok(()), *sim.state());
        sim.run(steps, |tick| {
            line.clear();
            let _ = tick.write_csv_row(&mut line);
            if io_result.is_ok() {
                io_result = file.write_all(line.as_bytes());
            }
            last = tick.state;
        })?;
        io_result?;
        file.flush()?;
        let symbol = fig.channel.symbol();
        println!(
            "| {} | {symbol}(0) = {} rad | {:.4} | {} |",
            fig.figure,
            fig.initial_angle,
            fig.residual_percent(&last),
            fig.claimed_residual_percent
        );
    }
    println!("\nwrote {}/fig02.csv … fig10.csv", out.display());
    Ok(())
}
