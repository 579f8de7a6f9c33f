//! Control laws of the thesis and desired trajectories: pure functions of
//! (model, state, reference, gains).
pub mod delay;
pub mod hybrid;
pub mod impact;
pub mod trajectory;
pub mod compensation;
