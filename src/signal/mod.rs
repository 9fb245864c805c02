//! Signal processing for the chapter-4 analysis: five-point differentiation
//! on irregular time stamps and moving-average filters. Missing values are
//! NaN and never produce a number: any output whose stencil or window touches
//! a NaN is NaN.

pub mod diff;
pub mod filter;

pub use diff::{Differencing, Stencil};
pub use filter::{Filter, FilterKind};
