//! The `granavg` command line.

mod allocator;
mod cli;
mod cmd;
mod signals;

use anyhow::Result;
use clap::Parser;
use cli::{Cli, Command};
use std::io::{self, Write};
use std::process::ExitCode;

fn main() -> ExitCode {
    allocator::configure();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(e),
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) if e.chain().any(|c| c.is::<cli::UsageError>()) => {
            let msg = format!("{e:#}").replace('\n', " ");
            let _ = writeln!(io::stderr(), "{msg} (see granavg --help)");
            ExitCode::from(2)
        }
        Err(e) => {
            let msg = format!("{e:#}").replace('\n', " ");
            let _ = writeln!(io::stderr(), "{msg}");
            ExitCode::from(1)
        }
    }
}

/// Help and version go to stdout with status 0; a bad command line is one line on stderr
/// with status 2.
fn clap_exit(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = write!(io::stdout(), "{}", e.render());
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            }
        }
        _ => {
            // clap's message runs to the first blank line (a missing argument is named on the
            // line after "the following required arguments were not provided:").
            let text = e.render().to_string();
            let message: Vec<&str> = text
                .lines()
                .map(str::trim)
                .skip_while(|l| l.is_empty())
                .take_while(|l| !l.is_empty())
                .collect();
            let first = if message.is_empty() {
                "bad command line".to_string()
            } else {
                message.join(" ")
            };
            let _ = writeln!(io::stderr(), "{first} (see granavg --help)");
            ExitCode::from(2)
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    // serde_json's writer wraps the io error in its own (`info --json | head`).
    e.chain().any(|c| {
        c.downcast_ref::<io::Error>()
            .is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe)
            || c.downcast_ref::<serde_json::Error>()
                .and_then(serde_json::Error::io_error_kind)
                == Some(io::ErrorKind::BrokenPipe)
    })
}

fn run(cli: Cli) -> Result<()> {
    granavg_readers::placed_file::set_sync(cli.sync);
    match cli.command {
        Command::Average(args) => cmd::average::run(&args),
        Command::Simulate(args) => cmd::simulate::run(args),
        Command::Info(args) => cmd::info::run(&args),
        Command::Accuracy(args) => cmd::accuracy::run(&args),
        Command::Demo(args) => cmd::demo::run(&args),
        Command::Reproduce(args) => cmd::reproduce::run(&args),
    }
}
