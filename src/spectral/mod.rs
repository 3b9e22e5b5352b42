//! Chebyshev–Gauss–Lobatto machinery on [0, 1]: nodes, differentiation, quadrature,
//! coefficients, interpolation and integration. Knows nothing about the rod.

mod chebyshev;
mod dct;
mod grid;
pub mod kernels;
pub mod lu_factor;
pub mod trig;

pub use chebyshev::{evaluate_series, tail_size};
pub use grid::{Grid, lobatto_interpolate};
pub(crate) use grid::{clenshaw_curtis_weights, lobatto_weight, mat_vec};
