//! Placeholder lib while modules land.
#![deny(missing_docs)]
pub mod diagnostics {
    //! tmp
    /// tmp
    #[derive(Debug, Clone, PartialEq)]
    pub struct Diagnostics;
    /// tmp
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub enum EmptyStage {
        /// tmp
        Stage(usize),
    }
    impl std::fmt::Display for EmptyStage {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "x")
        }
    }
}
pub mod terminal {
    //! tmp
    /// tmp
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub enum TerminalChoice {
        /// tmp
        MaxRci,
    }
}
pub mod error;
pub mod expanded;
pub mod lqr;
pub mod model;
pub mod tighten;
pub use error::{Error, Result};
pub use expanded::ExpandedLti;
pub use lqr::{DareOptions, Lqr, dlqr};
pub use model::{ContinuousLti, DelayedLti, discretize};
