//! `teachbots scenario list|show`: the built-in scenarios, and their TOML to copy and edit.

use teachbots_sim::Scenario;
use teachbots_sim::scenario::BUILTINS;

#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// List the built-in scenarios.
    List,
    /// Print a built-in scenario's TOML (copy it to a file, edit it, run the file).
    Show {
        /// The scenario name (see `teachbots scenario list`).
        name: String,
    },
}

pub fn run(cmd: Command) -> anyhow::Result<()> {
    match cmd {
        Command::List => {
            for (name, _) in BUILTINS {
                let s = Scenario::builtin(name)?;
                println!("{name:<16} {:>2} robots  {}", s.robots.len(), s.description);
            }
            Ok(())
        }
        Command::Show { name } => {
            let text = Scenario::builtin_text(&name)
                .ok_or_else(|| teachbots_sim::ScenarioError::Unknown(name.clone()))?;
            print!("{text}");
            Ok(())
        }
    }
}
