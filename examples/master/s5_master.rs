//! A chapter-5 or chapter-6 scenario (S5-line, S5-ellipse, S5-space; S6-line, S6-space) run by a
//! Rust master through the `fmi` crate: the trajectory, plant and controller FMUs of
//! `examples/scenarios/<family>.toml` in the Gauss–Seidel loop of `examples/_scenario.py` (or a
//! Jacobi loop), with the summary and the CSV of `examples/s5_line.py` (of `examples/s6_line.py`
//! when the controller is FlexCompensation).
//!
//! ```sh
//! cargo run --release -p flexarm-master -- examples/scenarios/s5_line.toml hybrid \
//!     [--dist dist] [--step 1e-3] [--start-time 0] [--csv out.csv] [--jacobi] [--all-outputs] [--exact]
//! ```
//!
//! A chapter-4 scenario (S4-impact, S4-space: the controller ImpactImpedance) records the list of
//! `examples/s4_space.py` and prints the first impact's figures ([`master::s4`]).
//! `--all-outputs` runs any scenario file (S4, S6 too): it records every Real output of every
//! unit and prints no chapter-5 summary. `--exact` writes the CSV's numbers in the shortest form
//! that reads back to the same double, so that runs on two platforms compare bit for bit.
#[path = "mod.rs"]
mod master;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use master::cosim::{Master, Method};
use master::{s4, s5, s6};
use master::scenario::Scenario;

const USAGE: &str = "usage: s5_master <scenario.toml> <case> [--dist dist] [--step h] [--start-time t0] [--csv out.csv] [--jacobi] [--all-outputs] [--exact]";

struct Args {
    scenario: PathBuf,
    case: String,
    dist: PathBuf,
    step: Option<f64>,
    start_time: f64,
    csv: Option<PathBuf>,
    method: Method,
    all_outputs: bool,
    exact: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut positional = Vec::new();
    let (mut dist, mut step, mut start_time, mut csv, mut method) = (PathBuf::from("dist"), None, 0.0, None, Method::GaussSeidel);
    let (mut all_outputs, mut exact) = (false, false);
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |flag: &str| args.next().ok_or(format!("{flag} needs a value"));
        match arg.as_str() {
            "--dist" => dist = value("--dist")?.into(),
            "--step" => {
                let text = value("--step")?;
                step = Some(text.parse::<f64>().map_err(|e| format!("--step {text}: {e}"))?);
            }
            "--start-time" => {
                let text = value("--start-time")?;
                start_time = text.parse::<f64>().map_err(|e| format!("--start-time {text}: {e}"))?;
            }
            "--csv" => csv = Some(value("--csv")?.into()),
            "--jacobi" => method = Method::Jacobi,
            "--all-outputs" => all_outputs = true,
            "--exact" => exact = true,
            "-h" | "--help" => return Err(USAGE.into()),
            flag if flag.starts_with("--") => return Err(format!("unknown option {flag}\n{USAGE}")),
            _ => positional.push(arg),
        }
    }
    let [scenario, case] = <[String; 2]>::try_from(positional).map_err(|_| USAGE.to_string())?;
    Ok(Args { scenario: scenario.into(), case, dist, step, start_time, csv, method, all_outputs, exact })
}

/// Prints the FMUs' warnings and errors (the `fmi` crate forwards the FMI logger to `log`).
struct StderrLog;

impl log::Log for StderrLog {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Warn
    }
    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            eprintln!("[{} {}] {}", record.level(), record.target(), record.args());
        }
    }
    fn flush(&self) {}
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let scenario = Scenario::from_file(&args.scenario)?;
    let master = Master::load(&scenario, &args.dist, &args.case, args.method, args.step, None)?.starting_at(args.start_time)?;
    for note in master.notes() {
        println!("note: {note}");
    }
    let chapter6 = s6::is_chapter6(&master);
    let impact = !args.all_outputs && s4::is_impact(&master);
    let (record, n) = if args.all_outputs {
        (master.outputs(), master.array_len("plant", "q"))
    } else if impact {
        let n = master.array_len("plant", "q");
        (s4::record_list(n, s5::task_dimension(&master)), n)
    } else {
        let n = s5::joints(&master)?;
        let m = s5::task_dimension(&master);
        (if chapter6 { s6::record_list(n, m) } else { s5::record_list(n, m) }, n)
    };
    let clock = Instant::now();
    let data = master.run(&record)?;
    let wall = clock.elapsed().as_secs_f64();
    let method = match args.method {
        Method::GaussSeidel => "Gauss-Seidel",
        Method::Jacobi => "Jacobi",
    };
    println!("{} {} ({method} master, h = {} s, {} joints)", scenario.name, args.case, master.step(), n);
    println!(
        "{} s simulated in {wall:.2} s wall time: {:.2}x real time ({} communication steps)",
        master.stop_time(),
        master.stop_time() / wall,
        data.time.len() - 1
    );
    if impact {
        let stiffness = scenario.case.get(&args.case).and_then(|c| c.get("plant")).and_then(|p| p.get("surface.stiffness")).and_then(|k| k.as_float());
        match stiffness {
            Some(k) => println!("{}", s4::summary(&args.case, s4::Metrics::of(&data, s5::task_dimension(&master), k)?.as_ref())),
            None => println!("{}: no surface.stiffness in the case, no impact figures", args.case),
        }
    } else if !args.all_outputs {
        if chapter6 {
            println!("{}", s6::summary(&args.case, &s6::Metrics::of(&data, n, s5::task_dimension(&master))?));
        } else {
            println!("{}", s5::summary(&args.case, &s5::Metrics::of(&data, n)?));
        }
    }
    if let Some(path) = &args.csv {
        if args.exact { data.write_exact_csv(path)? } else { data.write_csv(path)? }
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(args) => args,
        Err(message) => {
            eprintln!("{message}");
            return ExitCode::from(2);
        }
    };
    if log::set_logger(&StderrLog).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
