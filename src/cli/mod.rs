//! Command-line interface: argument definitions shared by the subcommands and dispatch.

/// println! that ends the process quietly when stdout is closed (`elastica … | head`).
macro_rules! say {
    ($($t:tt)*) => { $crate::cli::emit(format_args!($($t)*), true) };
}

/// print! with the same behaviour on a closed stdout.
macro_rules! say_raw {
    ($($t:tt)*) => { $crate::cli::emit(format_args!($($t)*), false) };
}

/// eprintln! that does not panic when stderr is closed (e.g. `2>&1 | head -1`).
macro_rules! say_err {
    ($($t:tt)*) => { $crate::cli::emit_err(format_args!($($t)*)) };
}

mod bench;
mod dynamics;
mod equilibria;
mod figure;
mod morph;
mod phase;
mod render;
mod replay;
mod shard;
mod solve;
mod sweep;
mod values;

use crate::model::{ParamError, Params, Regime, Resolution, TipBc};
use anyhow::Result;
use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "elastica",
    version,
    about = "Equilibria of a sagging elastica that senses its curvature and actuates against it (arXiv:2509.17572)",
    allow_negative_numbers = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// (window) Close after this many frames with a solution on screen (tests, demos).
    #[arg(long, global = false)]
    pub quit_after: Option<usize>,
    /// (window) Save a screenshot of the window to this PNG before closing (needs --quit-after).
    #[arg(long)]
    pub screenshot: Option<std::path::PathBuf>,
    /// (window) Start from the default settings instead of the saved ones.
    #[arg(long)]
    pub fresh: bool,
    /// (window) Open in the shape-morphing mode (paper Fig. 4).
    #[arg(long)]
    pub morphing: bool,
    /// (window) Open on a preset (see --list-presets).
    #[arg(long, conflicts_with = "scenario")]
    pub preset: Option<String>,
    /// (window) Open on a scenario file (a branch scenario sets the sliders and the
    /// x-axis; a morphing scenario opens the morphing mode at its first point).
    #[arg(long)]
    pub scenario: Option<std::path::PathBuf>,
    /// Print the presets, one per line: name, a tab, its description.
    #[arg(long)]
    pub list_presets: bool,
    /// (window) Classroom mode: fullscreen, larger text, lessons as buttons, only the
    /// sliders in use, the current values in large type.
    #[arg(long)]
    pub classroom: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve one parameter point and print κ0, ỹ(1), x̃(1).
    Solve(solve::SolveArgs),
    /// Continue a branch in one parameter (natural or pseudo-arclength).
    Sweep(sweep::SweepArgs),
    /// The rod in time: overdamped motion from rest or an equilibrium (t in units of τ).
    Dynamics(dynamics::DynamicsArgs),
    /// Every equilibrium found at one point (deflated Newton), with stability.
    Equilibria(equilibria::EquilibriaArgs),
    /// Transition points over a parameter grid (paper Fig. 2C / Fig. 3).
    Phase(phase::PhaseArgs),
    /// Join the parts of a sharded phase diagram or morphing landscape (--shard K/N --out OUT) into OUT.
    Merge(phase::MergeArgs),
    /// PNG frame sequences from a scenario file, in place of the paper's videos.
    Render(render::RenderArgs),
    /// The paper's figures from this model's solvers: PNG and CSV per figure.
    Figure(figure::FigureArgs),
    /// Shape morphing at one (K, W): the shape error and the achieved shape (paper Fig. 4).
    Morph(morph::MorphArgs),
    /// The morphing error landscape E(K, W), W*(K) and its power-law fit.
    MorphLandscape(morph::LandscapeArgs),
    /// Replay the published fixed-point iteration beside the true equilibria.
    Replay(replay::ReplayArgs),
    /// Time the standard cases; one JSON line per case.
    Bench(bench::BenchArgs),
}

/// Model parameters as command-line flags.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Gravito-bending number G = ρgL³/B_p (may be negative).
    #[arg(
        long = "G",
        visible_alias = "g",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub g: f64,
    /// Feedback gain A = k_s k_a / B_p (negative: destabilising).
    #[arg(
        long = "A",
        visible_alias = "a",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub a: f64,
    /// Sensing kernel width W_s = σ/L in [0, 1] (0: local sensing).
    #[arg(
        long = "Ws",
        visible_alias = "ws",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub ws: f64,
    /// Actuation kernel width W_a = γ/L in [0, 1] (0: local actuation).
    #[arg(
        long = "Wa",
        visible_alias = "wa",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub wa: f64,
    /// Prescribed tip curvature θ'(1) = α (global regime only).
    #[arg(long = "alpha", default_value_t = 0.0, allow_negative_numbers = true)]
    pub alpha: f64,
    /// Regime: local, mixed and nonlocal are implied by the widths (checked if given);
    /// global must be asked for.
    #[arg(long, value_enum)]
    pub regime: Option<values::RegimeArg>,
    /// Tip condition.
    #[arg(long, value_enum, default_value = "paper")]
    pub bc: values::BcArg,
    /// Chebyshev degree N in [8, 2048], or auto (every point passes the resolution test).
    #[arg(long = "N", value_name = "N|auto", default_value = "auto", value_parser = values::resolution, allow_hyphen_values = true)]
    pub n: Resolution,
    /// Kernel strength.
    #[arg(long, value_enum, default_value = "stated")]
    pub convention: values::ConventionArg,
    /// Rod thickness h = d/L for self-contact, in [0, 0.2]; 0 turns contact off (the
    /// model as stated, where the centreline may pass through itself).
    #[arg(long = "h", default_value_t = crate::model::DEFAULT_THICKNESS, allow_negative_numbers = true)]
    pub h: f64,
    /// Make the clamp's wall x = 0 solid: the rod may not pass behind it.
    #[arg(long)]
    pub wall: bool,
    /// Dimensionless contact penalty stiffness k̂ (k = k̂/h²) to start from; the solver
    /// raises it by √10 a step (at most 10⁴ times) until the penetration is below 1 % of
    /// h, and labels the state penetrating where Newton fails first.
    #[arg(long, default_value_t = crate::model::DEFAULT_STIFFNESS, allow_negative_numbers = true)]
    pub stiffness: f64,
}

impl ModelArgs {
    /// Validated parameters and resolution; errors name the flag and the value.
    pub fn params(&self) -> Result<(Params, Resolution), ParamError> {
        let bc: TipBc = self.bc.into();
        let regime: Option<Regime> = self.regime.map(Regime::from);
        let mut p = Params {
            g: self.g,
            a: self.a,
            ws: self.ws,
            wa: self.wa,
            alpha: self.alpha,
            global: false,
            bc,
            convention: self.convention.into(),
            h: self.h,
            wall: self.wall,
            stiffness: self.stiffness,
        };
        if regime == Some(Regime::Global) {
            p.global = true;
        } else if let Some(r) = regime {
            p.check_regime(r)?;
        }
        if !p.global && self.alpha != 0.0 {
            return Err(ParamError::AlphaWithoutGlobal(self.alpha));
        }
        p.validate()?;
        p.check_global_inputs()?;
        Ok((p, self.n))
    }
}

/// An error that means the user stopped the command (Ctrl-C): the binary exits 130.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// A hint for a command line clap refused: a flag followed by a non-numeric value
/// starting with '-' (`--G -inf`) is read as two flags.
pub fn parse_hint(args: &[String]) -> Option<String> {
    args.windows(2).find_map(|w| {
        let value = w[1].to_ascii_lowercase();
        let special = ["-inf", "-infinity", "-nan"].contains(&value.as_str());
        (w[0].starts_with("--") && !w[0].contains('=') && special).then(|| {
            format!(
                "a value starting with '-' that is not a plain number is read as a flag; write {}={}",
                w[0], w[1]
            )
        })
    })
}

/// Exit status for an error from `run`: 130 when interrupted, else 2.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    if e.downcast_ref::<Interrupted>().is_some() {
        130
    } else {
        2
    }
}

/// Writes to stdout; a closed pipe ends the process with success, like a Unix filter.
pub fn emit(args: std::fmt::Arguments<'_>, newline: bool) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let result = out.write_fmt(args).and_then(|()| {
        if newline {
            out.write_all(b"\n")
        } else {
            Ok(())
        }
    });
    if let Err(e) = result {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        emit_err(format_args!("error: cannot write to stdout: {e}"));
        std::process::exit(1);
    }
}

pub use crate::output::emit_err;

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Solve(args)) => solve::run(&args),
        Some(Command::Sweep(args)) => sweep::run(&args),
        Some(Command::Equilibria(args)) => equilibria::run(&args),
        Some(Command::Dynamics(args)) => dynamics::run(&args),
        Some(Command::Phase(args)) => phase::run(&args),
        Some(Command::Merge(args)) => phase::merge(&args),
        Some(Command::Render(args)) => render::run(&args),
        Some(Command::Figure(args)) => figure::run(&args),
        Some(Command::Morph(args)) => morph::run(&args),
        Some(Command::MorphLandscape(args)) => morph::run_landscape(&args),
        Some(Command::Replay(args)) => replay::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        None => {
            if cli.screenshot.is_some() && cli.quit_after.is_none() {
                anyhow::bail!("--screenshot needs --quit-after N (the frame at which to take it)");
            }
            let autopilot = cli
                .quit_after
                .map(|frames| crate::app::Autopilot::new(frames, cli.screenshot.clone()));
            if cli.list_presets {
                for p in crate::app::builtin_presets() {
                    say!("{}\t{}: {}", p.id, p.name, p.description);
                }
                return Ok(());
            }
            let mut mode = if cli.morphing {
                crate::app::Mode::Morphing
            } else {
                crate::app::Mode::SelfWeight
            };
            let initial = window_start(&cli, &mut mode)?;
            crate::app::run_window(autopilot, cli.fresh, mode, initial, cli.classroom)
        }
    }
}

/// The settings `--preset` or `--scenario` open the window with (None: saved or default).
fn window_start(cli: &Cli, mode: &mut crate::app::Mode) -> Result<Option<crate::app::Settings>> {
    if let Some(name) = &cli.preset {
        let presets = crate::app::builtin_presets();
        let Some(p) = presets.iter().find(|p| &p.id == name || &p.name == name) else {
            let valid: Vec<&str> = presets.iter().map(|p| p.id.as_str()).collect();
            anyhow::bail!("unknown preset {name:?}; valid: {}", valid.join(", "));
        };
        let mut s = p.settings.clone();
        s.enforce_regime();
        return Ok(Some(s));
    }
    let Some(path) = &cli.scenario else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("cannot read scenario {}: {e}", path.display()))?;
    let file = path.display().to_string();
    if crate::render::is_morph_scenario(&text) {
        let sc = crate::render::MorphScenario::parse(&file, &text)?;
        let mut s = crate::app::Settings::default();
        let [k, w] = sc.path[0];
        s.morph.g = sc.landscape.g;
        s.morph.k = k;
        s.morph.w = w;
        s.morph.target = sc.target.to_string();
        s.morph.pinned = sc.landscape.tip == crate::morph::MorphTip::Pinned;
        if let Some(wa) = sc.landscape.wa {
            s.morph.link_wa = false;
            s.morph.wa = wa;
        }
        *mode = crate::app::Mode::Morphing;
        return Ok(Some(s));
    }
    let sc = crate::render::Scenario::parse(&file, &text)?;
    Ok(Some(crate::app::Settings::from_scenario(&sc)))
}
