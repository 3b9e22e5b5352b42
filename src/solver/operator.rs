//! The linear part of the discretised equation for one (N, W_s, W_a), cached so that a
//! change of G or A costs no kernel rebuild: L(A) = D² + A·D·K_a·K_s·D.

use super::affine::AffineShape;
use super::contact::ContactBasis;
use crate::model::{Convention, kernel_matrix, kernel_matrix_dw};
use crate::spectral::Grid;
use faer::Mat;
use std::sync::{Arc, Mutex, OnceLock};

/// Feedback operators on one grid for given kernel widths.
#[derive(Debug)]
pub struct Operator {
    pub grid: Arc<Grid>,
    pub ws: f64,
    pub wa: f64,
    /// Kernel strength convention (every kernel of width w scaled by `convention.scale(w)`).
    pub convention: Convention,
    /// S = K_s D θ, the sensed curvature.
    pub sensing: Arc<Mat<f64>>,
    /// m_a / A = K_a K_s D θ, the actuation moment per unit gain.
    pub moment: Mat<f64>,
    /// D K_a K_s D, the derivative of the actuation moment per unit gain.
    pub feedback: Mat<f64>,
    /// Worst quadrature error of the two kernels on the constant function.
    pub kernel_error: f64,
    /// K_a (None for W_a = 0, the identity), for the width derivatives.
    actuation: Option<Mat<f64>>,
    /// ∂K_s/∂w and ∂K_a/∂w, built on first use (only continuation in a width needs them).
    sensing_dw: OnceLock<Mat<f64>>,
    actuation_dw: OnceLock<Mat<f64>>,
    last_linear: Mutex<Option<(u64, Arc<Mat<f64>>)>>,
    /// The contact samples of the last thickness asked for.
    contact_basis: Mutex<Option<Arc<ContactBasis>>>,
    /// S's point-independent parts with the paper's tip row, built on first use.
    affine: OnceLock<Arc<AffineShape>>,
}

impl Operator {
    pub fn new(grid: Arc<Grid>, ws: f64, wa: f64) -> Self {
        Self::with_convention(grid, ws, wa, Convention::Stated)
    }

    /// The operators with every kernel of width w scaled by `convention.scale(w)`.
    pub fn with_convention(grid: Arc<Grid>, ws: f64, wa: f64, convention: Convention) -> Self {
        let d = grid.d1();
        let kernel = |w: f64| {
            (w > 0.0).then(|| {
                let (k, err) = kernel_matrix(&grid, w);
                let c = convention.scale(w);
                (if c == 1.0 { k } else { faer::Scale(c) * &k }, err)
            })
        };
        let (ks, ka) = (kernel(ws), kernel(wa));
        let kernel_error = [&ks, &ka]
            .iter()
            .filter_map(|k| k.as_ref().map(|k| k.1))
            .fold(0.0, f64::max);
        let sensing = match &ks {
            Some((k, _)) => k * d,
            None => d.clone(),
        };
        let actuation = ka.map(|k| k.0);
        let moment = match &actuation {
            Some(k) => k * &sensing,
            None => sensing.clone(),
        };
        let feedback = if ws == 0.0 && wa == 0.0 {
            grid.d2().clone()
        } else {
            d * &moment
        };
        Self {
            grid,
            ws,
            wa,
            convention,
            sensing: Arc::new(sensing),
            moment,
            feedback,
            kernel_error,
            actuation,
            sensing_dw: OnceLock::new(),
            actuation_dw: OnceLock::new(),
            last_linear: Mutex::new(None),
            contact_basis: Mutex::new(None),
            affine: OnceLock::new(),
        }
    }

    /// K_a, or `None` when W_a = 0 (the identity).
    pub fn actuation(&self) -> Option<&Mat<f64>> {
        self.actuation.as_ref()
    }

    /// ∂K_s/∂w (sensing = true) or ∂K_a/∂w at this operator's width, exact for whichever
    /// quadrature built the kernel; `None` at width 0, where it does not exist.
    pub fn kernel_dw(&self, sensing: bool) -> Option<&Mat<f64>> {
        let (w, cell) = if sensing {
            (self.ws, &self.sensing_dw)
        } else {
            (self.wa, &self.actuation_dw)
        };
        (w > 0.0).then(|| {
            cell.get_or_init(|| {
                // d/dw [c(w) K(w)] = c K′ + c′ K
                let dk = kernel_matrix_dw(&self.grid, w);
                match self.convention {
                    Convention::Stated => dk,
                    c => {
                        faer::Scale(c.scale(w)) * &dk
                            + faer::Scale(c.scale_dw()) * &kernel_matrix(&self.grid, w).0
                    }
                }
            })
        })
    }

    /// The contact samples for `m` points on this grid (built on first use, kept for
    /// the last `m` asked for).
    pub fn contact_basis(&self, m: usize) -> Arc<ContactBasis> {
        let mut last = self.contact_basis.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(b) = last.as_ref()
            && b.m == m
        {
            return b.clone();
        }
        let b = Arc::new(ContactBasis::new(self.grid.clone(), m));
        *last = Some(b.clone());
        b
    }

    /// The interior operator's point-independent parts with the paper's tip row θ′(1) = 0
    /// (the last row of D), built on first use.
    pub fn affine_shape(&self) -> Arc<AffineShape> {
        self.affine
            .get_or_init(|| {
                let d = self.grid.d1();
                let n = self.grid.degree();
                let tip: Vec<f64> = (0..=n).map(|j| d[(n, j)]).collect();
                Arc::new(AffineShape::of(self, &tip))
            })
            .clone()
    }

    pub fn matches(&self, n: usize, ws: f64, wa: f64) -> bool {
        self.grid.degree() == n
            && self.ws.to_bits() == ws.to_bits()
            && self.wa.to_bits() == wa.to_bits()
    }

    /// L = D² + A·D K_a K_s D (A = 0 gives the passive operator), memoised for the last
    /// gain asked for, so that sweeps in G build it once; a sweep in A refills the same
    /// matrix in place once no system holds it.
    pub fn linear(&self, a: f64) -> Arc<Mat<f64>> {
        let mut last = self.last_linear.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((bits, l)) = last.as_ref()
            && *bits == a.to_bits()
        {
            return l.clone();
        }
        let d2 = self.grid.d2();
        let fill = |l: &mut Mat<f64>| {
            if a == 0.0 {
                l.copy_from(d2);
            } else {
                crate::spectral::kernels::add_scaled_columns(l, d2, a, &self.feedback);
            }
        };
        // a sweep in A asks for a new gain at every point: refill the last matrix in
        // place when no system holds it any more
        if let Some((bits, l)) = last.as_mut()
            && let Some(m) = Arc::get_mut(l)
        {
            fill(m);
            *bits = a.to_bits();
            return l.clone();
        }
        let mut l = Mat::zeros(d2.nrows(), d2.ncols());
        fill(&mut l);
        let l = Arc::new(l);
        *last = Some((a.to_bits(), l.clone()));
        l
    }
}
