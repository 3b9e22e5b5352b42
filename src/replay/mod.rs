//! A replay of the iteration the published curves appear to come from (issue 10): a
//! fixed-point iteration θ ← θ − J₀⁻¹ R(θ) whose Jacobian keeps only D² and the two
//! boundary rows, run for a fixed number of iterations on a coarse grid, warm-started
//! from the last converged state of the sweep, with the paper's kernel convention.
//! Where it stops converging it alternates between states far from any equilibrium.
//! Every replayed state is reported with its residual and never as an equilibrium; the
//! true Newton equilibrium is computed beside it.

use crate::continuation::SweepParam;
use crate::model::{Params, Resolution};
use crate::solver::{Lu, Solution, Solver, System, inf_norm};
use faer::Mat;
use serde::Serialize;

/// How the replay runs.
#[derive(Debug, Clone, Copy)]
pub struct ReplayOptions {
    pub iterations: usize,
    /// Chebyshev degree of the replay grid (the equilibria use automatic resolution).
    pub n: usize,
    /// ‖R‖∞ below which the iteration counts as converged.
    pub tol: f64,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            iterations: 1000,
            n: 32,
            tol: 1e-10,
        }
    }
}

/// One point of the replayed sweep, with the equilibrium beside it.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayPoint {
    pub value: f64,
    /// The replayed state (an equilibrium only when `converged`).
    pub kappa0: f64,
    pub tip_y: f64,
    pub residual: f64,
    pub converged: bool,
    pub iterations: usize,
    /// Spectral radius of I − J₀⁻¹J at the replayed state.
    pub contraction: Option<f64>,
    /// The same at the Newton equilibrium (on the replay grid): > 1 means the iteration
    /// cannot converge to that equilibrium however long it runs.
    pub contraction_at_equilibrium: Option<f64>,
    /// The Newton equilibrium at the same parameters (continued along the sweep).
    pub newton_kappa0: f64,
    pub newton_tip_y: f64,
    pub newton_residual: f64,
    pub newton_converged: bool,
    /// The replayed centreline (x, y) at 101 equal steps of s, for drawing.
    #[serde(skip)]
    pub shape: Vec<[f64; 2]>,
}

/// Replays the sweep of `param` through `values` from the straight rod.
pub fn replay(
    base: &Params,
    param: SweepParam,
    values: &[f64],
    opts: &ReplayOptions,
) -> Vec<ReplayPoint> {
    let n = opts.n;
    let mut solver = Solver::new(Resolution::Fixed(n));
    let mut newton = Solver::new(Resolution::Auto);
    let mut theta = vec![0.0; n + 1];
    let mut last_newton: Option<Solution> = None;
    let mut out = Vec::with_capacity(values.len());
    for &v in values {
        let p = param.set(base, v);
        let op = solver.operator(n, &p);
        let sys = System::new(&op, &p);
        // J₀: D² with the clamp row and the tip row θ′(1) = 0
        let d = op.grid.d1();
        let mut j0 = op.grid.d2().clone();
        for c in 0..=n {
            j0[(0, c)] = if c == 0 { 1.0 } else { 0.0 };
            j0[(n, c)] = d[(n, c)];
        }
        let mut lu = Lu::new(j0.as_ref());
        let mut state = theta.clone();
        let mut converged = false;
        let mut used = 0;
        let mut r = sys.residual(&state);
        for it in 0..opts.iterations {
            if inf_norm(&r) < opts.tol {
                converged = true;
                used = it;
                break;
            }
            let mut step = r.clone();
            lu.solve_in_place(&mut step);
            for (t, s) in state.iter_mut().zip(&step) {
                *t -= s;
            }
            r = sys.residual(&state);
            used = it + 1;
            if !inf_norm(&r).is_finite() {
                break;
            }
        }
        let residual = inf_norm(&r);
        converged |= residual < opts.tol;
        let rho = |at: &[f64], lu: &mut Lu| -> Option<f64> {
            // M = I − J₀⁻¹ J, column by column
            let j = sys.jacobian(at);
            let dim = n + 1;
            let mut m = Mat::<f64>::zeros(dim, dim);
            for c in 0..dim {
                let mut col: Vec<f64> = (0..dim).map(|i| j[(i, c)]).collect();
                lu.solve_in_place(&mut col);
                for i in 0..dim {
                    m[(i, c)] = if i == c { 1.0 } else { 0.0 } - col[i];
                }
            }
            m.eigenvalues()
                .ok()
                .map(|e| e.iter().map(|z| z.re.hypot(z.im)).fold(0.0, f64::max))
        };
        let contraction = if residual.is_finite() {
            rho(&state, &mut lu)
        } else {
            None
        };
        let grid = &op.grid;
        let kappa0 = grid.derivative(&state)[0];
        let sines: Vec<f64> = state.iter().map(|t| t.sin()).collect();
        let cy = grid.cumulative(&sines);
        let tip_y = cy[n];
        let cosines: Vec<f64> = state.iter().map(|t| t.cos()).collect();
        let cx = grid.cumulative(&cosines);
        let shape = (0..=100)
            .map(|i| {
                let t = i as f64 / 100.0;
                [grid.interpolate(&cx, t), grid.interpolate(&cy, t)]
            })
            .collect();
        let eq = match &last_newton {
            Some(prev) => newton.solve(&p, Some(prev)),
            None => newton.reach(&p).map(|(s, _)| s),
        };
        let (nk, ny, nr, nc) = match &eq {
            Ok(s) => (s.kappa0, s.tip_y, s.residual, true),
            Err(_) => (f64::NAN, f64::NAN, f64::NAN, false),
        };
        let contraction_at_equilibrium = eq.as_ref().ok().and_then(|s| {
            let on_grid: Vec<f64> = op
                .grid
                .nodes()
                .iter()
                .map(|&t| crate::spectral::lobatto_interpolate(s.s(), &s.theta, t))
                .collect();
            rho(&on_grid, &mut lu)
        });
        if let Ok(s) = eq {
            last_newton = Some(s);
        }
        if converged {
            theta = state;
        }
        out.push(ReplayPoint {
            value: v,
            kappa0,
            tip_y,
            residual,
            converged,
            iterations: used,
            contraction,
            contraction_at_equilibrium,
            newton_kappa0: nk,
            newton_tip_y: ny,
            newton_residual: nr,
            newton_converged: nc,
            shape,
        });
    }
    out
}

/// CSV of a replay: one row per point, the replayed state beside the equilibrium.
pub fn replay_csv(
    base: &Params,
    param: SweepParam,
    opts: &ReplayOptions,
    points: &[ReplayPoint],
) -> String {
    let mut out = format!(
        "# replay of the published fixed-point iteration (Jacobian D² and the boundary rows only), \
         {} iterations on N = {}, warm-started from the last converged state; kernel convention {}\n\
         # replay_* columns are NOT equilibria unless replay_converged; newton_* are the equilibria\n\
         # G = {}, A = {}, Ws = {}, Wa = {} (the swept {} varies)\n\
         {},replay_kappa0,replay_tip_y,replay_residual,replay_converged,replay_iterations,contraction,contraction_at_equilibrium,newton_kappa0,newton_tip_y,newton_residual,newton_converged\n",
        opts.iterations,
        opts.n,
        base.convention,
        base.g,
        base.a,
        base.ws,
        base.wa,
        param.name(),
        param.name()
    );
    for p in points {
        let c = p.contraction.map(|c| format!("{c:.6}")).unwrap_or_default();
        let ce = p
            .contraction_at_equilibrium
            .map(|c| format!("{c:.6}"))
            .unwrap_or_default();
        out += &format!(
            "{},{:.12},{:.12},{:.6e},{},{},{c},{ce},{:.12},{:.12},{:.3e},{}\n",
            p.value,
            p.kappa0,
            p.tip_y,
            p.residual,
            p.converged,
            p.iterations,
            p.newton_kappa0,
            p.newton_tip_y,
            p.newton_residual,
            p.newton_converged
        );
    }
    out
}

/// The replay as a figure: κ0 and ỹ(1) of the replayed states (markers; red where the
/// iteration did not converge) over the equilibria (line), and the residuals on a log axis.
pub fn replay_figure(
    base: &Params,
    param: SweepParam,
    opts: &ReplayOptions,
    points: &[ReplayPoint],
) -> crate::figures::Figure {
    use crate::figures::{BLACK, Figure, Panel, Style};
    let x = param.name();
    let mut panels = Vec::new();
    for (title, y, get, get_n) in [
        (
            "κ0",
            "κ0",
            (|p: &ReplayPoint| p.kappa0) as fn(&ReplayPoint) -> f64,
            (|p: &ReplayPoint| p.newton_kappa0) as fn(&ReplayPoint) -> f64,
        ),
        (
            "ỹ(1)",
            "ỹ(1)",
            |p: &ReplayPoint| p.tip_y,
            |p: &ReplayPoint| p.newton_tip_y,
        ),
    ] {
        let mut panel = Panel::new(
            &format!("{title}: equilibria and the replayed iteration"),
            x,
            y,
        );
        panel.add(
            "equilibrium (Newton)",
            format!("{title} of the Newton equilibrium"),
            points
                .iter()
                .filter(|p| p.newton_converged)
                .map(|p| [p.value, get_n(p)])
                .collect(),
            Style::Solid,
            BLACK,
        );
        panel.add(
            "replay, converged",
            format!("{title} of the replayed state where the iteration converged (an equilibrium)"),
            points
                .iter()
                .filter(|p| p.converged)
                .map(|p| [p.value, get(p)])
                .collect(),
            Style::Markers,
            [31, 119, 180],
        );
        panel.add(
            "replay, NOT an equilibrium",
            format!(
                "{title} of the replayed state after the last iteration, where it did not converge"
            ),
            points
                .iter()
                .filter(|p| !p.converged && p.residual.is_finite())
                .map(|p| [p.value, get(p)])
                .collect(),
            Style::Markers,
            [214, 39, 40],
        );
        panels.push(panel);
    }
    let mut res = Panel::new("residual ‖R‖∞", x, "‖R‖∞");
    res.log_y = true;
    res.add(
        "replay",
        "‖R‖∞ of the replayed state",
        points
            .iter()
            .filter(|p| p.residual > 0.0)
            .map(|p| [p.value, p.residual])
            .collect(),
        Style::Markers,
        [214, 39, 40],
    );
    res.add(
        "Newton",
        "‖R‖∞ of the Newton equilibrium",
        points
            .iter()
            .filter(|p| p.newton_residual > 0.0)
            .map(|p| [p.value, p.newton_residual])
            .collect(),
        Style::Markers,
        BLACK,
    );
    panels.push(res);
    Figure {
        name: "replay".into(),
        title: format!(
            "Replay of the published iteration at G = {}, W_s = {}, W_a = {}",
            base.g, base.ws, base.wa
        ),
        notes: vec![
            format!(
                "θ ← θ − J₀⁻¹R(θ), J₀ = D² with the boundary rows, {} iterations on N = {}, warm-started from the last converged state",
                opts.iterations, opts.n
            ),
            format!(
                "kernel convention: {}; red markers are not equilibria",
                base.convention
            ),
        ],
        panels,
        columns: 3,
    }
}
