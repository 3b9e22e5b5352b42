//! The nonlinear boundary-value solver: cached operators, Newton on a fixed grid,
//! automatic resolution, and the homotopy that reaches hard points from the straight rod.

mod dense;
mod error;
mod homotopy;
mod newton;
mod operator;
mod solution;
mod solve;
mod stability;

pub use dense::Lu;
pub use error::SolveError;
pub use homotopy::HomotopyReport;
pub use newton::{NewtonOptions, NewtonRun, System};
pub use operator::Operator;
pub use solution::{ShapePoint, Solution, Summary};
pub use solve::{AUTO_TAIL_TOL, Solver};
pub use stability::{Stability, stability_of};
