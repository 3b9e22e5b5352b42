//! `elastica morph` (one point of shape morphing) and `elastica morph-landscape` (the
//! error landscape E(K, W), W*(K) and its power-law fit; the paper's Fig. 4).

use crate::model::Resolution;
use crate::morph::{
    Axis, Landscape, LandscapePoint, LandscapeSpec, MorphParams, MorphTip, Morpher, Target,
    fit_json, landscape_csv, wstar_csv,
};
use crate::output::write_atomic;
use anyhow::{Context, Result, bail};
use clap::Args;
use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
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
    /// Compute only part K of N of the width lines (every N-th, from line K−1) and write
    /// OUT.part-K-of-N beside OUT; `elastica merge OUT` then writes what one run would.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<super::shard::Shard>,
}

/// What defines a landscape run, as its part files record it (the merge rebuilds the
/// same run from it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Job {
    #[serde(rename = "G")]
    g: String,
    #[serde(rename = "K")]
    k: String,
    #[serde(rename = "W")]
    w: String,
    #[serde(rename = "Wa")]
    wa: Option<f64>,
    target: Option<String>,
    target_csv: Option<PathBuf>,
    /// FNV-1a of the target CSV's bytes: the merge refuses a file that changed.
    target_csv_fnv: Option<String>,
    tip: String,
    #[serde(rename = "N")]
    n: String,
    no_png: bool,
}

/// FNV-1a (64 bit) of a file's bytes, as hex.
fn fnv_of(path: &std::path::Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    Ok(format!("{hash:016x}"))
}

impl Job {
    fn of(args: &LandscapeArgs) -> Result<Self> {
        Ok(Self {
            g: args.g.clone(),
            k: args.k.clone(),
            w: args.w.clone(),
            wa: args.wa,
            target: args.target.target.clone(),
            target_csv: args.target.target_csv.clone(),
            target_csv_fnv: args.target.target_csv.as_deref().map(fnv_of).transpose()?,
            tip: args
                .target
                .tip
                .to_possible_value()
                .map_or_else(String::new, |v| v.get_name().to_string()),
            n: args.target.n.to_string(),
            no_png: args.no_png,
        })
    }

    fn args(&self, out: &std::path::Path) -> Result<LandscapeArgs> {
        if let Some(path) = &self.target_csv
            && self.target_csv_fnv.as_deref() != Some(fnv_of(path)?.as_str())
        {
            bail!(
                "--target-csv {} is not the file the shards read (it changed, or resolves to another file here)",
                path.display()
            );
        }
        Ok(LandscapeArgs {
            g: self.g.clone(),
            k: self.k.clone(),
            w: self.w.clone(),
            wa: self.wa,
            target: TargetArgs {
                target: self.target.clone(),
                target_csv: self.target_csv.clone(),
                tip: super::values::TipArg::from_str(&self.tip, true)
                    .map_err(|e| anyhow::anyhow!("tip {:?}: {e}", self.tip))?,
                n: super::values::resolution(&self.n)?,
            },
            out: out.to_path_buf(),
            no_png: self.no_png,
            shard: None,
        })
    }
}

/// The landscapes a run computes (one per G) and the morpher they share.
fn plan(args: &LandscapeArgs) -> Result<(Vec<LandscapeSpec>, Morpher)> {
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
    Ok((specs, morpher))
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
    let (specs, morpher) = plan(args)?;
    if let Some(shard) = args.shard {
        return run_shard(args, shard, &specs, &morpher);
    }
    let w = specs[0].w;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let bar = width_bar(specs.len() * w.count);
    let mut results = Vec::new();
    for spec in &specs {
        let l = crate::morph::landscape(&morpher, spec, &|_, _| bar.inc(1), None)?;
        results.push(l);
    }
    bar.finish_and_clear();
    write_outputs(args, &morpher, &results)
}

/// The progress bar over `len` width lines.
fn width_bar(len: usize) -> ProgressBar {
    ProgressBar::new(len as u64).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} widths {elapsed} (eta {eta})")
            .expect("valid template"),
    )
}

/// Grid line `i` of a run: landscape i / (width count), width i % (width count).
fn line_of(specs: &[LandscapeSpec], i: usize) -> (usize, usize) {
    let nw = specs[0].w.count;
    (i / nw, i % nw)
}

/// Solves this shard's width lines and writes its part file (nothing else).
fn run_shard(
    args: &LandscapeArgs,
    shard: super::shard::Shard,
    specs: &[LandscapeSpec],
    morpher: &Morpher,
) -> Result<()> {
    use rayon::prelude::*;
    let total = specs.len() * specs[0].w.count;
    let mine: Vec<usize> = (0..total).filter(|&i| shard.owns(i)).collect();
    let bar = width_bar(mine.len());
    let lines: Vec<(usize, Vec<LandscapePoint>)> = mine
        .par_iter()
        .map(|&i| {
            let (ig, iw) = line_of(specs, i);
            let w = specs[ig].w.values()[iw];
            let line = crate::morph::width_line(morpher, &specs[ig], w, None)?;
            bar.inc(1);
            Ok((i, line))
        })
        .collect::<Result<_, crate::morph::MorphError>>()?;
    bar.finish_and_clear();
    let spec = serde_json::to_string(&Job::of(args)?)?;
    let mut text = super::shard::header("morph-landscape", &spec, shard, total);
    for (i, line) in &lines {
        for p in line {
            text += &format!(
                "P\t{i}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n",
                p.k,
                p.w,
                p.error,
                u8::from(p.converged),
                u8::from(p.resolved),
                p.n,
                u8::from(p.self_intersecting)
            );
        }
    }
    text += super::shard::END;
    let path = shard.path(&args.out);
    write_atomic(&path, text.as_bytes())?;
    say!(
        "part {} of {}: {} of {total} width lines in {}",
        shard.k,
        shard.n,
        lines.len(),
        path.display()
    );
    Ok(())
}

/// Joins the parts of a sharded landscape run into the files one run writes: the grid
/// points come from the parts; W*(K) is refined (one bracketed search per gain) and
/// fitted here, as an unsharded run does after its grid.
pub fn merge_landscape(out: &std::path::Path, parts: &[super::shard::Part]) -> Result<()> {
    let first = &parts[0];
    let job: Job = serde_json::from_str(&first.spec)
        .with_context(|| format!("{}: unreadable spec", first.file.display()))?;
    let args = job.args(out)?;
    let (specs, morpher) = plan(&args)?;
    let nk = specs[0].k.count;
    let (ks, ws) = (specs[0].k.values(), specs[0].w.values());
    if first.total != specs.len() * specs[0].w.count {
        bail!(
            "{}: the line count does not fit the spec",
            first.file.display()
        );
    }
    let mut lists = Vec::with_capacity(parts.len());
    for part in parts {
        let mut lines: Vec<(usize, Vec<LandscapePoint>)> = Vec::new();
        for (row, l) in &part.rows {
            let at = || part.at(*row);
            let num = |s: &str| part.num(*row, s);
            let count = |s: &str| part.count(*row, s);
            let f: Vec<&str> = l.split('\t').collect();
            let flag = |s: &str| match s {
                "0" => Ok(false),
                "1" => Ok(true),
                _ => bail!("{}: bad flag {s:?}", at()),
            };
            let ["P", i, k, w, e, conv, res, n, cross] = f.as_slice() else {
                bail!("{}: unexpected row {l:?} (the file is damaged)", at());
            };
            let i = count(i)?;
            let (ig, iw) = line_of(&specs, i);
            let j = match lines.last() {
                Some((last, pts)) if *last == i => pts.len(),
                _ => 0,
            };
            let expected = (
                ks.get(j).copied().unwrap_or(f64::NAN),
                ws.get(iw).copied().unwrap_or(f64::NAN),
            );
            if ig >= specs.len() || (num(k)?, num(w)?) != expected {
                bail!(
                    "{}: point {j} of line {i} is not at (K, W) = ({}, {}) of the grid (the file is damaged)",
                    at(),
                    expected.0,
                    expected.1
                );
            }
            let point = LandscapePoint {
                k: num(k)?,
                w: num(w)?,
                error: num(e)?,
                converged: flag(conv)?,
                resolved: flag(res)?,
                n: count(n)?,
                self_intersecting: flag(cross)?,
            };
            match lines.last_mut() {
                Some((j, pts)) if *j == i && pts.len() < nk => pts.push(point),
                _ => lines.push((i, vec![point])),
            }
        }
        if let Some((i, pts)) = lines.iter().find(|(_, pts)| pts.len() != nk) {
            bail!(
                "{}: line {i} has {} points, not {nk} (the file is damaged)",
                part.file.display(),
                pts.len()
            );
        }
        lists.push((part.file.clone(), lines));
    }
    let lines = super::shard::assemble(out, first.total, lists)?;
    let nw = specs[0].w.count;
    let mut results = Vec::with_capacity(specs.len());
    for (ig, spec) in specs.iter().enumerate() {
        let points: Vec<LandscapePoint> = lines[ig * nw..(ig + 1) * nw]
            .iter()
            .flatten()
            .copied()
            .collect();
        results.push(crate::morph::finish(&morpher, spec, points, None)?);
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_outputs(&args, &morpher, &results)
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
