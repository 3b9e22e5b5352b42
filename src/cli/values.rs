//! The command line's enumerated values as clap value enums (so `--help` and a wrong
//! value list the choices), each mapped onto the library's own type.

use crate::continuation::Along;
use crate::model::{Convention, ParamError, Regime, Resolution, TipBc};
use crate::morph::MorphTip;
use clap::ValueEnum;

/// `--bc`: the tip condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BcArg {
    /// θ'(1) = 0, the paper's condition.
    Paper,
    /// zero total moment at the tip: θ'(1) + m_a(1) = 0.
    Moment,
}

impl From<BcArg> for TipBc {
    fn from(b: BcArg) -> Self {
        match b {
            BcArg::Paper => TipBc::Paper,
            BcArg::Moment => TipBc::Moment,
        }
    }
}

/// `--regime` of a single point or sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RegimeArg {
    /// W_s = W_a = 0.
    Local,
    /// exactly one width positive.
    Mixed,
    /// both widths positive.
    Nonlocal,
    /// kernels spanning the rod: θ'(1) = α.
    Global,
}

impl From<RegimeArg> for Regime {
    fn from(r: RegimeArg) -> Self {
        match r {
            RegimeArg::Local => Regime::Local,
            RegimeArg::Mixed => Regime::Mixed,
            RegimeArg::Nonlocal => Regime::Nonlocal,
            RegimeArg::Global => Regime::Global,
        }
    }
}

/// `--regime` of a phase diagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PhaseRegimeArg {
    /// axes G, W, A/W.
    Mixed,
    /// axes G, W_a, A/(W_s W_a) at a fixed --Ws.
    Nonlocal,
}

/// `--convention`: the kernels' strength.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ConventionArg {
    /// the model as written.
    Stated,
    /// every kernel × 2√(2π)W, the published computation's normalisation.
    Paper,
}

impl From<ConventionArg> for Convention {
    fn from(c: ConventionArg) -> Self {
        match c {
            ConventionArg::Stated => Convention::Stated,
            ConventionArg::Paper => Convention::Paper,
        }
    }
}

/// `--along`: the axis a phase diagram continues along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AlongArg {
    /// the gravito-bending number.
    #[value(name = "G", alias = "g")]
    G,
    /// the scaled gain (A/W or A/(W_s W_a)).
    #[value(alias = "AoverW", alias = "AoverWsWa")]
    Gain,
}

impl From<AlongArg> for Along {
    fn from(a: AlongArg) -> Self {
        match a {
            AlongArg::G => Along::G,
            AlongArg::Gain => Along::Gain,
        }
    }
}

/// `--tip` of shape morphing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TipArg {
    /// moment-free tip, the physical rod.
    Free,
    /// θ(1) = θ̃(1) held by an external moment (comparison only).
    Pinned,
}

impl From<TipArg> for MorphTip {
    fn from(t: TipArg) -> Self {
        match t {
            TipArg::Free => MorphTip::Free,
            TipArg::Pinned => MorphTip::Pinned,
        }
    }
}

/// `--after-runaway` of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AfterRunawayArg {
    /// follow the nearest equilibrium, flagged by its stability.
    Follow,
    /// end the sweep where the rod ran away.
    Stop,
}

/// `--N`: an integer degree in [8, 2048] or `auto`.
pub fn resolution(text: &str) -> Result<Resolution, ParamError> {
    text.parse()
}
