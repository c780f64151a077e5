//! `uavtrack preset [NAME]`: list the built-in scenarios or print one.

use uavtrack::scenario::presets;

/// Arguments of `preset`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Preset to print as TOML; without it, list them all.
    pub name: Option<String>,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    match &args.name {
        None => {
            for (name, description, _) in presets::PRESETS {
                println!("{name:<10} {description}");
            }
        }
        Some(name) => {
            // Validate the name through the library for a uniform message.
            uavtrack::Scenario::preset(name)?;
            print!("{}", presets::toml(name).unwrap_or_default());
        }
    }
    Ok(())
}
