//! `uavtrack`: UAV path planning for target tracking.
//!
//! Parse → validate → run. Exit status 0 on success, 2 on bad input (a
//! message naming the problem on stderr), 1 on any other failure.

mod args;
mod commands;
mod output;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// UAV path planning for target tracking (nominal belief-state optimisation).
#[derive(Debug, Parser)]
#[command(name = "uavtrack", version, about, long_about = None)]
struct Cli {
    /// Worker threads for parallel solvers and Monte Carlo (default: all
    /// cores; at most 1024).
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate the objective J of a plan.
    Evaluate(commands::evaluate::Args),
    /// Plan controls over the horizon with a chosen solver.
    Plan(commands::plan::Args),
    /// List the built-in scenarios, or print one as TOML.
    Preset(commands::preset::Args),
    /// Write the MINLP of the full or pruned action tree (CPLEX LP format).
    ExportMinlp(commands::export::Args),
    /// Run the receding-horizon closed loop once; CSV + trajectory plot.
    Simulate(commands::simulate::Args),
    /// Monte Carlo study of the closed loop for one or more planners.
    Montecarlo(commands::montecarlo::Args),
    /// Run every experiment of the seed paper; CSV, plots and report.md.
    Reproduce(commands::reproduce::Args),
}

fn main() -> ExitCode {
    restore_sigpipe();
    let cli = Cli::parse();
    if let Err(e) = configure_threads(cli.threads) {
        return report(e);
    }
    let result = match &cli.command {
        Command::Evaluate(a) => commands::evaluate::run(a),
        Command::Plan(a) => commands::plan::run(a),
        Command::Preset(a) => commands::preset::run(a),
        Command::ExportMinlp(a) => commands::export::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Montecarlo(a) => commands::montecarlo::run(a),
        Command::Reproduce(a) => commands::reproduce::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => report(e),
    }
}

/// Gives SIGPIPE back its default action, as every Unix filter has it: when
/// the reader of stdout goes away (`uavtrack plan --json | head -1`) the
/// process ends quietly instead of panicking in `println!`. Output files are
/// written atomically elsewhere, so nothing partial is left behind.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in `main`, before any thread exists;
    // setting a signal's disposition to SIG_DFL has no other precondition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn configure_threads(threads: Option<usize>) -> anyhow::Result<()> {
    if let Some(n) = threads {
        args::check_flag("--threads", n as u64, uavtrack::limits::MAX_THREADS as u64)?;
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| anyhow::anyhow!("cannot configure {n} threads: {e}"))?;
    }
    Ok(())
}

/// Prints the error chain and maps it to the exit status.
fn report(e: anyhow::Error) -> ExitCode {
    eprintln!("error: {e:#}");
    if args::is_bad_input(&e) {
        ExitCode::from(2)
    } else {
        ExitCode::from(1)
    }
}
