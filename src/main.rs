//! The `elastica` binary: parses the command line and hands over to the library's CLI.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = match elastica::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            let args: Vec<String> = std::env::args().collect();
            if e.use_stderr()
                && let Some(hint) = elastica::cli::parse_hint(&args)
            {
                elastica::cli::emit_err(format_args!("\ntip: {hint}"));
            }
            return std::process::ExitCode::from(e.exit_code().clamp(0, 255) as u8);
        }
    };
    match elastica::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            elastica::cli::emit_err(format_args!("error: {e:#}"));
            std::process::ExitCode::from(elastica::cli::exit_code(&e))
        }
    }
}
