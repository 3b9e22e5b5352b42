//! `elastica morph` (one point of shape morphing) and `elastica morph-landscape` (the
//! error landscape E(K, W), W*(K) and its power-law fit; the paper's Fig. 4).

use crate::model::Resolution;
use crate::morph::{
    Axis, Landscape, LandscapeSpec, MorphParams, MorphTip, Morpher, Target, fit_json,
    landscape_csv, wstar_csv,
};
use crate::output::write_atomic;
use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// The target and how the tip is held, shared by both commands.
#[derive(Debug, Clone, Args)]
pub struct TargetArgs {
    /// Target curvature κ_t(s) as an expression in s (default: the paper's).
    #[arg(long, allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Target curvature from a CSV of (s, kappa) rows covering [0, 1] (Floater–Hormann interpolation, degree 3).
    #[arg(long, conflicts_with = "target")]
    pub target_csv: Option<PathBuf>,
    /// Tip: free (moment-free, the physical rod) or pinned (θ(1) = θ̃(1) by an external moment; comparison only).
    #[arg(long, value_enum, default_value = "free")]
    pub tip: super::values::TipArg,
    /// Chebyshev degree N in [8, 2048], or auto.
    #[arg(long = "N", value_name = "N|auto", default_value = "auto", value_parser = super::values::resolution)]
    pub n: Resolution,
}

impl TargetArgs {
    pub fn target(&self) -> Result<Target> {
        Ok(match (&self.target, &self.target_csv) {
            (Some(text), _) => Target::expression(text).context("--target")?,
            (None, Some(path)) => Target::from_csv(path).context("--target-csv")?,
            (None, None) => Target::default(),
        })
    }

    pub fn tip(&self) -> Result<MorphTip> {
        Ok(self.tip.into())
    }

    pub fn resolution(&self) -> Result<Resolution> {
        Ok(self.n)
    }
}

#[derive(Debug, Args)]
pub struct MorphArgs {
    /// Gravito-bending number G.
    #[arg(long = "G", default_value_t = 1.0, allow_negative_numbers = true)]
    pub g: f64,
    /// Actuation gain K.
    #[arg(long = "K", default_value_t = 1.5, allow_negative_numbers = true)]
    pub k: f64,
    /// Sensing width W in [0, 1].
    #[arg(long = "W", default_value_t = 0.1, allow_negative_numbers = true)]
    pub w: f64,
    /// Actuation width W_a in [0, 1] (default: W).
    #[arg(long = "Wa", allow_negative_numbers = true)]
    pub wa: Option<f64>,
    #[command(flatten)]
    pub target: TargetArgs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Write s, x, y, x_t, y_t, θ, θ_t, m_a to this CSV.
    #[arg(long)]
    pub shape: Option<PathBuf>,
}

pub fn run(args: &MorphArgs) -> Result<()> {
    let p = MorphParams {
        g: args.g,
        k: args.k,
        w: args.w,
        wa: args.wa,
        tip: args.target.tip()?,
    };
    p.validate()?;
    let morpher = Morpher::new(args.target.target()?, args.target.resolution()?);
    let sol = morpher.solve_converged(&p, None)?;
    if let Some(path) = &args.shape {
        write_atomic(path, sol.shape_csv().as_bytes())?;
    }
    let s = sol.summary();
    if args.json {
        say!("{}", serde_json::to_string(&s)?);
    } else {
        say!("target      κ_t(s) = {}", morpher.target());
        say!("tip         {}", s.tip);
        say!("E           {:.12e}", s.error);
        say!("kappa0      {:.12}", s.kappa0);
        say!("tip_y       {:.12}", s.y1);
        say!("tip_x       {:.12}", s.x1);
        say!("iterations  {}", s.iterations);
        say!("residual    {:.3e}", s.residual);
        say!(
            "N           {} (trailing coefficients {:.1e}, kernel quadrature {:.1e}): {}",
            s.n,
            s.tail,
            s.kernel_error,
            if s.resolved {
                "resolved"
            } else {
                "UNDER-RESOLVED"
            }
        );
        if s.self_intersecting {
            say!(
                "shape       PASSES THROUGH ITSELF (this model has no contact: not a physical state)"
            );
        }
        if let Some(path) = &args.shape {
            say!("profiles    {}", path.display());
        }
    }
    if !s.resolved {
        bail!(
            "the morphed shape is under-resolved at N = {} (tail {:.1e}); use --N auto or a larger N",
            s.n,
            s.tail
        );
    }
    Ok(())
}

#[derive(Debug, Args)]
pub struct LandscapeArgs {
    /// Gravito-bending number(s) G, comma-separated for several landscapes.
    #[arg(long = "G", default_value = "1", allow_hyphen_values = true)]
    pub g: String,
    /// Gain axis start:end:count.
    #[arg(long = "K", default_value = "0.5:2.5:80", allow_hyphen_values = true)]
    pub k: String,
    /// Width axis start:end:count (within [0, 1]).
    #[arg(long = "W", default_value = "0:0.5:80", allow_hyphen_values = true)]
    pub w: String,
    /// Fixed actuation width (default: W_a = W at every point).
    #[arg(long = "Wa")]
    pub wa: Option<f64>,
    #[command(flatten)]
    pub target: TargetArgs,
    /// Output folder (landscape.csv, wstar.csv, fit.json, landscape.png).
    #[arg(long, default_value = "morph-landscape")]
    pub out: PathBuf,
    /// Skip the PNG (no GPU adapter needed).
    #[arg(long)]
    pub no_png: bool,
}

fn parse_gs(text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|g| g.is_finite())
                .with_context(|| format!("--G: {v:?} is not a finite number"))
        })
        .collect()
}

pub fn run_landscape(args: &LandscapeArgs) -> Result<()> {
    let gs = parse_gs(&args.g)?;
    let k = Axis::parse("K", &args.k)?;
    let w = Axis::parse("W", &args.w)?;
    let tip = args.target.tip()?;
    let specs: Vec<LandscapeSpec> = gs
        .iter()
        .map(|&g| LandscapeSpec {
            g,
            k,
            w,
            wa: args.wa,
            tip,
        })
        .collect();
    for s in &specs {
        s.validate()?;
    }
    let morpher = Morpher::new(args.target.target()?, args.target.resolution()?);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let bar = ProgressBar::new((specs.len() * w.count) as u64).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} widths {elapsed} (eta {eta})")
            .expect("valid template"),
    );
    let mut results = Vec::new();
    for spec in &specs {
        let l = crate::morph::landscape(&morpher, spec, &|_, _| bar.inc(1), None)?;
        results.push(l);
    }
    bar.finish_and_clear();
    write_outputs(args, &morpher, &results)
}

fn write_outputs(args: &LandscapeArgs, morpher: &Morpher, results: &[Landscape]) -> Result<()> {
    let target = morpher.target();
    write_atomic(
        &args.out.join("landscape.csv"),
        landscape_csv(target, results).as_bytes(),
    )?;
    write_atomic(
        &args.out.join("wstar.csv"),
        wstar_csv(target, results).as_bytes(),
    )?;
    write_atomic(
        &args.out.join("fit.json"),
        serde_json::to_string_pretty(&fit_json(results))?.as_bytes(),
    )?;
    if !args.no_png {
        for l in results {
            let name = if results.len() == 1 {
                "landscape.png".to_string()
            } else {
                format!("landscape_G{}.png", l.spec.g)
            };
            let png = crate::render::landscape_png(l, &format!("κ_t(s) = {target}"), 1200, 800)
                .context("drawing the landscape (use --no-png without a GPU adapter)")?;
            write_atomic(&args.out.join(name), &png)?;
        }
    }
    for l in results {
        match &l.fit {
            Some(f) => say!(
                "G = {}: W* ≈ {:.4} (K − {:.4})^{:.4}  (rms log residual {:.2e}, {} points{})",
                l.spec.g,
                f.c,
                f.k_star,
                f.zeta,
                f.residual,
                f.points,
                if f.k_star_at_bound {
                    "; K* at the search bound"
                } else {
                    ""
                }
            ),
            None => say!("G = {}: fewer than 3 interior minima, no fit", l.spec.g),
        }
    }
    say!("wrote {}", args.out.display());
    Ok(())
}
