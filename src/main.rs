//! The `pathwave` command line: one module per command in `cli/`, each a thin layer over the
//! library's API (`pathwave::api`).

mod cli;

use clap::{CommandFactory, FromArgMatches};
use cli::{Cli, Command};

fn main() {
    let command = cli::bench::scene_optional_for_efficiency(Cli::command());
    let cli = Cli::from_arg_matches(&command.get_matches()).unwrap_or_else(|e| e.exit());
    let result = match cli.command {
        Command::Render(args) => cli::render::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Devices => cli::devices::run(),
        Command::Merge(args) => cli::merge::run(&args),
        Command::Info(args) => cli::info::run(&args),
        Command::Explain(args) => cli::explain::run(&args),
        Command::Diff(args) => match cli::diff::run(&args) {
            Ok(true) => Ok(()),
            Ok(false) => std::process::exit(1),
            Err(e) => {
                // 1 means "the images differ": bad input is 2.
                eprintln!("error: {e:#}");
                std::process::exit(2);
            }
        },
    };
    if let Err(e) = result {
        eprintln!("error: {}", cli::describe(&e));
        std::process::exit(1);
    }
}
