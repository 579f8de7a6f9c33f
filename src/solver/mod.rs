//! ODE integration for doStep: Dormand–Prince 5(4) (DOPRI5) with step-size control, its
//! 4th-order continuous extension and event location; and a fixed-step classical RK4 for the
//! controllers' short integrations inside one communication step.
//!
//! States are fixed-size matrices `SMatrix<f64, R, C>` (an `SVector<f64, D>` is the case
//! `C = 1`); the plant integrates its `N × 4` state (q, q̇, q_m, q̇_m) without const-generic
//! arithmetic. Nothing here allocates.
//!
//! The DOPRI5 integrator is a struct the caller owns so that the last accepted step size carries over
//! from one call (one doStep) to the next; it is `Clone` + serde so that it is part of an FMU
//! state.
pub mod dopri5;
pub mod rk4;

pub use dopri5::*;
pub use rk4::{rk4, rk4_on, rk4_with_first_slope};
