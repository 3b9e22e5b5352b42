//! Command-line interface: argument definitions shared by the subcommands and dispatch.

mod bench;
mod solve;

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
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve one parameter point and print κ0, ỹ(1), x̃(1).
    Solve(solve::SolveArgs),
    /// Time the standard cases; one JSON line per case.
    Bench(bench::BenchArgs),
}

/// Model parameters as command-line flags.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Gravito-bending number G = ρgL³/B_p (may be negative).
    #[arg(long = "G", default_value_t = 1.0, allow_negative_numbers = true)]
    pub g: f64,
    /// Feedback gain A = k_s k_a / B_p (negative: destabilising).
    #[arg(long = "A", default_value_t = 0.0, allow_negative_numbers = true)]
    pub a: f64,
    /// Sensing kernel width W_s = σ/L in [0, 1] (0: local sensing).
    #[arg(long = "Ws", default_value_t = 0.0, allow_negative_numbers = true)]
    pub ws: f64,
    /// Actuation kernel width W_a = γ/L in [0, 1] (0: local actuation).
    #[arg(long = "Wa", default_value_t = 0.0, allow_negative_numbers = true)]
    pub wa: f64,
    /// Prescribed tip curvature θ'(1) = α (global regime only).
    #[arg(long = "alpha", default_value_t = 0.0, allow_negative_numbers = true)]
    pub alpha: f64,
    /// Regime: local, mixed, nonlocal (all implied by the widths; checked if given) or global.
    #[arg(long)]
    pub regime: Option<String>,
    /// Tip condition: paper (θ'(1) = 0) or moment (θ'(1) + m_a(1) = 0).
    #[arg(long, default_value = "paper")]
    pub bc: String,
    /// Chebyshev degree N in [8, 1024], or auto.
    #[arg(long = "N", default_value = "64")]
    pub n: String,
}

impl ModelArgs {
    /// Validated parameters and resolution; errors name the flag and the value.
    pub fn params(&self) -> Result<(Params, Resolution), ParamError> {
        let bc: TipBc = self.bc.parse()?;
        let regime: Option<Regime> = self.regime.as_deref().map(str::parse).transpose()?;
        let mut p = Params {
            g: self.g,
            a: self.a,
            ws: self.ws,
            wa: self.wa,
            alpha: self.alpha,
            global: false,
            bc,
        };
        if regime == Some(Regime::Global) {
            p.global = true;
        } else if let Some(r) = regime {
            p.check_regime(r)?;
        }
        p.validate()?;
        let resolution: Resolution = self.n.parse()?;
        Ok((p, resolution))
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Solve(args)) => solve::run(&args),
        Some(Command::Bench(args)) => bench::run(&args),
        None => {
            anyhow::bail!(
                "no subcommand given; try `elastica solve --G 8 --A 1.5 --Ws 0.22` or `elastica --help`"
            )
        }
    }
}
