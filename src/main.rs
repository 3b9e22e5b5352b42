//! The `elastica` binary: parses the command line and hands over to the library's CLI.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = elastica::cli::Cli::parse();
    match elastica::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
