//! `uavtrack evaluate`: J of a given plan.

use crate::args::{ScenarioArgs, load_plan};
use crate::output;
use std::path::PathBuf;
use uavtrack::{NboObjective, Parametrization, Plan};

/// Arguments of `evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Plan file (JSON, spec §7); default: the all-zero plan.
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let scenario = args.scenario.load()?;
    let plan = match &args.plan {
        Some(p) => load_plan(p, &scenario)?,
        None => Plan::zeros(&scenario.problem),
    };
    let mut obj = NboObjective::new(&scenario.problem);
    let j = obj.value(&plan.to_flat(), Parametrization::Controls);
    if !j.is_finite() {
        anyhow::bail!("the objective is not finite for this plan");
    }
    let eval = output::Evaluation::new(&scenario, &plan, &obj, j);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&eval.json())?);
    } else {
        print!("{}", eval.table());
    }
    Ok(())
}
