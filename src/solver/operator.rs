//! The linear part of the discretised equation for one (N, W_s, W_a), cached so that a
//! change of G or A costs no kernel rebuild: L(A) = D² + A·D·K_a·K_s·D.

use crate::model::kernel_matrix;
use crate::spectral::Grid;
use faer::Mat;
use std::sync::{Arc, Mutex};

/// Feedback operators on one grid for given kernel widths.
#[derive(Debug)]
pub struct Operator {
    pub grid: Arc<Grid>,
    pub ws: f64,
    pub wa: f64,
    /// S = K_s D θ, the sensed curvature.
    pub sensing: Mat<f64>,
    /// m_a / A = K_a K_s D θ, the actuation moment per unit gain.
    pub moment: Mat<f64>,
    /// D K_a K_s D, the derivative of the actuation moment per unit gain.
    pub feedback: Mat<f64>,
    /// Worst quadrature error of the two kernels on the constant function.
    pub kernel_error: f64,
    last_linear: Mutex<Option<(u64, Arc<Mat<f64>>)>>,
}

impl Operator {
    pub fn new(grid: Arc<Grid>, ws: f64, wa: f64) -> Self {
        let d = grid.d1();
        let (ks, es) = kernel_matrix(&grid, ws);
        let (ka, ea) = kernel_matrix(&grid, wa);
        let sensing = if ws > 0.0 { ks * d } else { d.clone() };
        let moment = if wa > 0.0 {
            ka * &sensing
        } else {
            sensing.clone()
        };
        let feedback = if ws == 0.0 && wa == 0.0 {
            grid.d2().clone()
        } else {
            d * &moment
        };
        let kernel_error = es.max(ea);
        Self {
            grid,
            ws,
            wa,
            sensing,
            moment,
            feedback,
            kernel_error,
            last_linear: Mutex::new(None),
        }
    }

    pub fn matches(&self, n: usize, ws: f64, wa: f64) -> bool {
        self.grid.degree() == n
            && self.ws.to_bits() == ws.to_bits()
            && self.wa.to_bits() == wa.to_bits()
    }

    /// L = D² + A·D K_a K_s D (A = 0 gives the passive operator), memoised for the last
    /// gain asked for, so that sweeps in G build it once.
    pub fn linear(&self, a: f64) -> Arc<Mat<f64>> {
        let mut last = self.last_linear.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((bits, l)) = last.as_ref()
            && *bits == a.to_bits()
        {
            return l.clone();
        }
        let mut l = self.grid.d2().clone();
        if a != 0.0 {
            l += faer::Scale(a) * &self.feedback;
        }
        let l = Arc::new(l);
        *last = Some((a.to_bits(), l.clone()));
        l
    }
}
