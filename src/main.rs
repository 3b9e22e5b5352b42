//! The `elastica` binary: parses the command line and hands over to the library's CLI.

use clap::Parser;

/// mimalloc for the binary: the solver's and the stability tracker's small matrices and
/// vectors (0.5 to 32 kB) are past glibc's per-thread cache, where its bins cost a fifth
/// of the classification's time (perf, session 24).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    quiet_runtime_dir();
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

/// Without XDG_RUNTIME_DIR (servers, CI, containers) the Vulkan loader behind the headless
/// renderer prints "error: XDG_RUNTIME_DIR is invalid or not set in the environment."
/// although nothing fails. A private folder of this user's, made here when missing,
/// keeps successful runs free of that line (a desktop session sets its own).
fn quiet_runtime_dir() {
    #[cfg(unix)]
    {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
        if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
            return;
        }
        let Ok(me) = std::fs::metadata("/proc/self") else {
            return;
        };
        let dir = std::env::temp_dir().join(format!("elastica-runtime-{}", me.uid()));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        // only a folder of this user's that nobody else can enter
        let private = std::fs::symlink_metadata(&dir).is_ok_and(|m| {
            m.is_dir() && m.uid() == me.uid() && m.permissions().mode() & 0o077 == 0
        });
        if private {
            // SAFETY: called first thing in `main`, before any other thread exists
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}
