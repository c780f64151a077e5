//! `uavtrack plan`: solve the NBO problem with a chosen solver.

use crate::args::{PlannerArgs, ScenarioArgs, load_plan};
use crate::output::PlanReport;
use std::path::PathBuf;
use uavtrack::{NboObjective, Parametrization};

/// Arguments of `plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub planner: PlannerArgs,
    /// Initial plan (JSON): the local solver's start, the multi-start's first.
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let scenario = args.scenario.load()?;
    let init = match &args.plan {
        Some(p) => Some(load_plan(p, &scenario)?),
        None => None,
    };
    let settings = args.planner.settings()?;
    let mut planner = settings.build()?;
    let outcome = planner.plan(&scenario.problem, init.as_ref())?;
    let mut obj = NboObjective::new(&scenario.problem);
    obj.value(&outcome.plan.to_flat(), Parametrization::Controls);
    let report = PlanReport {
        scenario: &scenario,
        outcome: &outcome,
        step_costs: obj.step_costs().to_vec(),
        time_limit: settings.time_limit(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report.json())?);
    } else {
        print!("{}", report.table());
    }
    Ok(())
}
