//! `uavtrack export-minlp`: the seed MINLP of the full or pruned tree in
//! CPLEX LP format (for SCIP, Gurobi, ...).

use crate::args::{BadInput, ScenarioArgs};
use std::path::PathBuf;
use uavtrack::minlp::{
    DEFAULT_EXPORT_NODE_BUDGET, ExportMethod, ExportOptions, minlp_lp_with_summary,
};

/// Arguments of `export-minlp`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Tree to export: `tree` (the full tree), `prune-a` or `prune-b`.
    #[arg(long, default_value = "tree", value_name = "NAME")]
    pub solver: String,
    /// Nodes kept per depth (prune-a, prune-b).
    #[arg(long, default_value_t = 10, value_name = "K")]
    pub k: usize,
    /// Weight w of PrunMethod-B (in [0, 1]).
    #[arg(long, default_value_t = 0.5, value_name = "W")]
    pub weight: f64,
    /// Largest tree (nodes) written.
    #[arg(long, default_value_t = DEFAULT_EXPORT_NODE_BUDGET, value_name = "NODES")]
    pub node_budget: u64,
    /// Output file (.lp); written atomically.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Print a JSON summary (sizes, the tree's optimum) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let scenario = args.scenario.load()?;
    if args.k == 0 {
        return Err(BadInput::new("--k: must be >= 1, got 0").into());
    }
    if !(0.0..=1.0).contains(&args.weight) {
        return Err(
            BadInput::new(format!("--weight: must be in [0, 1], got {}", args.weight)).into(),
        );
    }
    let method = match args.solver.as_str() {
        "tree" | "full" => ExportMethod::Full,
        "prune-a" => ExportMethod::PruneA { k: args.k },
        "prune-b" => ExportMethod::PruneB {
            k: args.k,
            w: args.weight,
        },
        other => {
            return Err(BadInput::new(format!(
                "--solver: the MINLP export takes tree, prune-a or prune-b, got '{other}'"
            ))
            .into());
        }
    };
    let options = ExportOptions {
        node_budget: args.node_budget,
        ..ExportOptions::new(method)
    };
    let (text, summary) = minlp_lp_with_summary(&scenario.problem, &options)?;
    uavtrack_report::write::atomic_write(&args.out, text.as_bytes())?;
    if args.json {
        let v = serde_json::json!({
            "out": args.out.display().to_string(),
            "tree": args.solver,
            "binaries": summary.binaries,
            "continuous": summary.continuous,
            "constraints": summary.constraints,
            "tree_optimum": summary.tree_optimum,
            "actions": summary.actions,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "wrote {}: {} binaries, {} continuous variables, {} constraints; best leaf of this tree J = {:.9}",
            args.out.display(),
            summary.binaries,
            summary.continuous,
            summary.constraints,
            summary.tree_optimum
        );
    }
    Ok(())
}
