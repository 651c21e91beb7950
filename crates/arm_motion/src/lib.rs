//! Moving the simulated arm: tool-centre-point paths followed with rapier's multibody IK, the
//! sweep of a transfer round the base ([`motion`]), and the top-down grasp that holds an object
//! with a fixed joint ([`grasp`]).

pub mod grasp;
pub mod motion;
