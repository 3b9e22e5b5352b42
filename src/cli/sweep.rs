//! `elastica sweep`: a branch in one parameter, by natural or pseudo-arclength continuation.

use super::ModelArgs;
use crate::continuation::{
    AfterLoss, ArclengthBounds, Branch, EventKind, SweepOptions, SweepParam, arclength, natural,
};
use crate::model::Params;
use crate::output::{num, write_atomic};
use crate::solver::Solver;
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Parameter to continue in: G, A, Ws, Wa or alpha.
    #[arg(long)]
    pub param: String,
    /// Value of the parameter at the start of the sweep.
    #[arg(long, allow_negative_numbers = true)]
    pub from: f64,
    /// Value of the parameter at the end of the sweep.
    #[arg(long, allow_negative_numbers = true)]
    pub to: f64,
    /// Points of a natural sweep; nominal steps across the range for --arclength.
    #[arg(long, default_value_t = 101)]
    pub steps: usize,
    /// Pseudo-arclength continuation (goes around folds) instead of natural.
    #[arg(long)]
    pub arclength: bool,
    /// Most points of an arclength sweep (default 50 × --steps); a branch that snakes
    /// through ever more folds stops there, marked partial.
    #[arg(long)]
    pub max_points: Option<usize>,
    /// Follow an arclength branch on where its folds accumulate (by default it stops
    /// there with a "folds accumulate" event: 11 folds, each spacing smaller than the
    /// one before, within 1 % of the range).
    #[arg(long)]
    pub through_accumulating_folds: bool,
    /// Skip the eigenvalue stability classification (faster).
    #[arg(long)]
    pub no_stability: bool,
    /// Write the branch as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print the branch as JSON.
    #[arg(long)]
    pub json: bool,
    /// Draw the branch (κ0 and ỹ(1), styled as in the window) into this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// After a branch ends and the rod runs away: follow the nearest equilibrium (follow)
    /// or stop the sweep there (stop).
    #[arg(long, value_enum, default_value = "follow")]
    pub after_runaway: super::values::AfterRunawayArg,
}

pub fn run(args: &SweepArgs) -> Result<()> {
    let (base, resolution) = args.model.params()?;
    let param: SweepParam = args.param.parse()?;
    if !args.from.is_finite() || !args.to.is_finite() {
        bail!(
            "--from and --to must be finite, got {} and {}",
            args.from,
            args.to
        );
    }
    if args.from == args.to {
        bail!("--from and --to are both {}: the range is empty", args.from);
    }
    if args.steps < 2 || args.steps > 1_000_000 {
        bail!("--steps must be between 2 and 1000000, got {}", args.steps);
    }
    if let Some(png) = &args.png
        && png.is_dir()
    {
        bail!("--png {} is a folder; give a file name", png.display());
    }
    let mut solver = Solver::new(resolution);
    let after_loss = match args.after_runaway {
        super::values::AfterRunawayArg::Follow => AfterLoss::Follow,
        super::values::AfterRunawayArg::Stop => AfterLoss::Stop,
    };
    let opts = SweepOptions {
        stability: !args.no_stability,
        after_loss,
        stop_at_accumulating_folds: !args.through_accumulating_folds,
        ..SweepOptions::default()
    };
    if args.through_accumulating_folds && !args.arclength {
        bail!("--through-accumulating-folds: folds are followed by --arclength sweeps only");
    }
    let max_points = args.max_points.unwrap_or(50 * args.steps);
    if args.max_points.is_some() && (max_points < 2 || !args.arclength) {
        bail!("--max-points {max_points}: it bounds an --arclength sweep, and must be at least 2");
    }
    let start = param.set(&base, args.from);
    // a spinner on a terminal (hidden otherwise): a long sweep shows where it is
    let bar = indicatif::ProgressBar::new_spinner().with_style(
        indicatif::ProgressStyle::with_template("{spinner} {elapsed} {msg}")
            .expect("valid template"),
    );
    // ticking on its own: one point can take minutes (a fold located on a touching coil
    // at N = 1024), and a frozen clock reads as a hang
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    let mut count = 0usize;
    let mut on_point = |p: &crate::continuation::BranchPoint,
                        _: Option<&crate::solver::Solution>| {
        count += 1;
        bar.set_message(format!(
            "{count} points · {param} = {} · N = {}",
            num(p.value),
            p.n
        ));
        bar.tick();
    };
    let branch = if args.arclength {
        let bounds = ArclengthBounds {
            from: args.from,
            to: args.to,
            steps: args.steps,
            max_points,
        };
        arclength(
            &mut solver,
            &start,
            param,
            bounds,
            None,
            &opts,
            &mut on_point,
        )?
    } else {
        let values = crate::continuation::grid(args.from, args.to, args.steps);
        natural(
            &mut solver,
            &start,
            param,
            &values,
            None,
            &opts,
            &mut on_point,
        )?
    };
    bar.finish_and_clear();
    let start_note = branch.start_off_rest.map_or_else(String::new, |end| {
        format!(
            "# start not connected to rest: the ramp's branch ended at {} = {}\n",
            end.param,
            num(end.value)
        )
    });
    let csv = format!(
        "# kernel convention: {}\n{start_note}{}",
        base.convention,
        branch.to_csv()
    );
    if let Some(path) = &args.csv {
        write_atomic(path, csv.as_bytes())?;
    }
    if let Some(path) = &args.png {
        let fixed: Vec<String> = [
            ("G", base.g),
            ("A", base.a),
            ("Ws", base.ws),
            ("Wa", base.wa),
        ]
        .into_iter()
        .filter(|(name, _)| *name != param.name())
        .map(|(name, v)| format!("{name} = {}", num(v)))
        .collect();
        let title = format!(
            "{} continuation in {param} from {} to {}: {} ({} tip)",
            branch.method,
            num(args.from),
            num(args.to),
            fixed.join(", "),
            base.bc
        );
        let notes = png_notes(&branch, &base, param);
        let fig = crate::figures::sweep_figure(&branch, &title, notes);
        write_atomic(path, &crate::render::figure_png(&fig, 1400, 620)?)?;
    }
    if args.json {
        say!("{}", serde_json::to_string(&branch)?);
        return Ok(());
    }
    say!(
        "{} continuation in {}: {} points, {} not converged{}",
        branch.method,
        param,
        branch.points.len(),
        branch.failed_count(),
        if branch.partial { " (partial)" } else { "" }
    );
    if let Some(end) = branch.start_off_rest {
        say!(
            "  the first point is not on the branch connected to rest: the ramp from the straight rod lost its branch at {} = {:.10} (a fold), and the sweep starts from the state Newton found beyond it",
            end.param,
            end.value
        );
    }
    for e in &branch.events {
        // a jump's state is the one landed on, at the next point's value; an event
        // between two points (placed at the step's midpoint) names both, and its state
        // is the second one's
        let (place, state_at) = match (branch.points.get(e.index), branch.bracket(e)) {
            (_, Some((a, b))) => (
                format!("between {param} = {a:.10} and {b:.10}"),
                format!(" at {param} = {b:.10}"),
            ),
            (Some(p), None) if e.kind == EventKind::Jump => (
                format!(
                    "after {param} = {:.10}, landing at {param} = {}",
                    e.value, p.value
                ),
                String::new(),
            ),
            _ => (format!("at {param} = {:.10}", e.value), String::new()),
        };
        say!(
            "  {:<18} {place}  (kappa0 {:.6}, tip_y {:.6}{state_at}){}",
            e.kind.name(),
            e.kappa0,
            e.tip_y,
            if e.note.is_empty() {
                String::new()
            } else {
                format!("  {}", e.note)
            }
        );
    }
    let unresolved = branch
        .points
        .iter()
        .filter(|p| p.kind.is_equilibrium() && !p.resolved)
        .count();
    if unresolved > 0 && resolution == crate::model::Resolution::Auto {
        // (under automatic resolution: a touching state whose solve on a finer grid
        // failed or whose change did not shrink, or the top of the ladder)
        say!(
            "  WARNING: {unresolved} points are under-resolved at their N (column resolved = false): automatic resolution could not confirm them on finer grids"
        );
    } else if unresolved > 0 {
        say!(
            "  WARNING: {unresolved} points are under-resolved at their N (column resolved = false); use --N auto"
        );
    }
    let crossing = branch.points.iter().filter(|p| p.self_intersecting).count();
    if crossing > 0 {
        say!(
            "  {crossing} points pass through themselves (column self_intersecting): equilibria of the equations, not of a real rod ({})",
            contact_words(&base)
        );
    }
    let touching = branch.points.iter().filter(|p| p.touching).count();
    let penetrating = branch.points.iter().filter(|p| p.penetrating).count();
    if touching > 0 {
        say!("  {touching} points rest on themselves (column touching)");
    }
    if penetrating > 0 {
        say!(
            "  WARNING: {penetrating} points penetrate deeper than 1 % of h (column penetrating): the penalty, not the rod, holds them"
        );
    }
    let jumps: Vec<_> = branch.events_of(EventKind::Jump).collect();
    for e in jumps {
        if let Some(p) = branch.points.get(e.index)
            && p.self_intersecting
        {
            say!(
                "  the jump after {param} = {:.6} lands on a shape that passes through itself (at {param} = {})",
                e.value,
                p.value
            );
        }
    }
    if branch.events.is_empty() {
        say!("  no jumps, folds or branch points");
    }
    if let Some(path) = &args.png {
        say!("picture written to {}", path.display());
    }
    if let Some(path) = &args.csv {
        say!("branch written to {}", path.display());
    } else {
        say_raw!("{csv}");
    }
    Ok(())
}

/// The notes under a sweep's PNG: the kernel convention, then what a reader must know
/// about the branch drawn — a start off the branch from rest, where and why an
/// arclength sweep stopped short, and how many points pass through themselves.
fn png_notes(branch: &Branch, base: &Params, param: SweepParam) -> Vec<String> {
    let mut notes = vec![format!("kernel convention: {}", base.convention)];
    if let Some(end) = branch.start_off_rest {
        notes.push(format!(
            "the start lies beyond the end of the branch connected to rest ({} = {:.6}): another branch",
            end.param, end.value
        ));
    }
    if let Some(e) = branch.events_of(EventKind::FoldsAccumulate).next() {
        let folds = branch.events_of(EventKind::Fold).count();
        notes.push(format!(
            "stopped after {folds} folds closing in on {param} ≈ {:.6} (folds accumulate; --through-accumulating-folds follows on)",
            e.value
        ));
    } else if branch.partial {
        notes.push(format!(
            "partial: stopped after {} points, before the end of the range",
            branch.points.len()
        ));
    }
    let crossing = branch.points.iter().filter(|p| p.self_intersecting).count();
    if crossing > 0 {
        notes.push(format!(
            "{crossing} of {} points pass through themselves ({})",
            branch.points.len(),
            contact_words(base)
        ));
    }
    notes
}

/// Why a shape can pass through itself: contact off, or through the penalty.
fn contact_words(p: &crate::model::Params) -> &'static str {
    if p.h > 0.0 {
        "through the contact penalty"
    } else {
        "contact is off, h = 0"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Resolution;

    /// The notes need no stability classification.
    fn unclassified() -> SweepOptions {
        SweepOptions {
            stability: false,
            ..SweepOptions::default()
        }
    }

    fn arclength_branch(base: &Params, to: f64, max_points: usize) -> Branch {
        let mut solver = Solver::new(Resolution::Auto);
        let bounds = ArclengthBounds {
            from: base.a,
            to,
            steps: 21,
            max_points,
        };
        let opts = unclassified();
        arclength(
            &mut solver,
            base,
            SweepParam::A,
            bounds,
            None,
            &opts,
            &mut |_, _| {},
        )
        .unwrap()
    }

    fn natural_branch(base: &Params, to: f64) -> Branch {
        let mut solver = Solver::new(Resolution::Auto);
        let values = crate::continuation::grid(base.a, to, 3);
        let opts = unclassified();
        natural(
            &mut solver,
            base,
            SweepParam::A,
            &values,
            None,
            &opts,
            &mut |_, _| {},
        )
        .unwrap()
    }

    /// The notes under a sweep's PNG say why an arclength sweep stopped short (folds
    /// accumulating, with their count and the value they close in on, or the point
    /// bound), that a start lies off the branch from rest, and how many points pass
    /// through themselves; a sweep with none of these has the convention alone.
    #[test]
    fn png_notes_say_where_and_why_a_sweep_stopped() {
        // the snake of G = 20, W_s = 0.3, W_a = 0.2 (h = 0): folds close in on A ≈ −2.6954
        let snake = Params::kernel(20.0, 0.0, 0.3, 0.2).without_contact();
        let branch = arclength_branch(&snake, -3.5, 1000);
        let notes = png_notes(&branch, &snake, SweepParam::A);
        // 17 folds, counted here from the turns of the branch's points in A (each located
        // fold is a point of its own, where the direction of travel in A reverses)
        let values: Vec<f64> = branch.points.iter().map(|p| p.value).collect();
        let turns = values
            .windows(3)
            .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0)
            .count();
        // 16 turns between points, and the 17th fold is the last point, where it stopped
        assert_eq!(turns, 16, "{values:?}");
        assert!(branch.points.last().unwrap().fold);
        let stop = notes
            .iter()
            .find_map(|n| n.strip_prefix("stopped after 17 folds closing in on A ≈ "))
            .unwrap_or_else(|| panic!("{notes:?}"));
        let value: f64 = stop.split_whitespace().next().unwrap().parse().unwrap();
        // the midpoint of the last two folds (−2.69149 … −2.69893), neither fold itself
        let at_folds: Vec<f64> = branch
            .points
            .iter()
            .filter(|p| p.fold)
            .map(|p| p.value)
            .collect();
        let (a, b) = (at_folds[at_folds.len() - 2], at_folds[at_folds.len() - 1]);
        assert!(
            (a.min(b) - -2.69893).abs() < 1e-5 && (a.max(b) - -2.69149).abs() < 1e-5,
            "{a} {b}"
        );
        assert!(
            (value - 0.5 * (a + b)).abs() < 1e-6,
            "{value} against {a}, {b}"
        );
        assert!(
            (value - a).abs() > 1e-3 && (value - b).abs() > 1e-3,
            "{value}"
        );
        assert!(stop.ends_with("(folds accumulate; --through-accumulating-folds follows on)"));
        // partial, but the reason is the folds: no second line for it
        assert!(
            branch.partial && !notes.iter().any(|n| n.starts_with("partial")),
            "{notes:?}"
        );

        // the same sweep cut short by its point bound before the folds close in
        let short = arclength_branch(&snake, -3.5, 20);
        assert_eq!(short.points.len(), 20);
        let notes = png_notes(&short, &snake, SweepParam::A);
        assert_eq!(
            notes[1..],
            [
                "partial: stopped after 20 points, before the end of the range",
                "1 of 20 points pass through themselves (contact is off, h = 0)"
            ],
            "{notes:?}"
        );

        // beyond the hysteresis fold at A = −3.4527 (G = 20, W_s = 0.3, h = 0): the coil,
        // not connected to rest, passing through itself at all three points
        let coil = Params::kernel(20.0, -3.5, 0.3, 0.0).without_contact();
        let notes = png_notes(&natural_branch(&coil, -3.0), &coil, SweepParam::A);
        assert_eq!(notes[0], "kernel convention: stated");
        assert_eq!(
            notes[1],
            "the start lies beyond the end of the branch connected to rest (A = -3.452674): another branch"
        );
        assert_eq!(
            notes[2],
            "3 of 3 points pass through themselves (contact is off, h = 0)"
        );
        assert_eq!(notes.len(), 3);
        // from A = −3.9 (on the branch from rest) the first point does not cross
        let deep = Params::kernel(20.0, -3.9, 0.3, 0.0).without_contact();
        let notes = png_notes(&natural_branch(&deep, -3.5), &deep, SweepParam::A);
        assert_eq!(
            notes[1..],
            ["2 of 3 points pass through themselves (contact is off, h = 0)"],
            "{notes:?}"
        );
        // a plain sweep: the convention alone
        let plain = Params::kernel(8.0, 0.0, 0.22, 0.0);
        let notes = png_notes(&natural_branch(&plain, 1.0), &plain, SweepParam::A);
        assert_eq!(notes, ["kernel convention: stated"]);
    }
}
