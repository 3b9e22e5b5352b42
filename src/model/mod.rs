//! The physical model: parameters and regimes, the Gaussian sensing/actuation kernels,
//! and the small-angle (linear) solutions used as references.

mod kernel;
pub mod linear;
mod params;
mod product;

pub use kernel::{gaussian_convolution, gaussian_convolution_dw, kernel_quadrature_error};
pub use params::{
    Convention, DEFAULT_STIFFNESS, DEFAULT_THICKNESS, MAX_N, MAX_THICKNESS, MIN_N, ParamError,
    Params, Regime, Resolution, TipBc, check_thickness,
};
pub use product::{convolve, kernel_error, kernel_matrix, kernel_matrix_dw};
