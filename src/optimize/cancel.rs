//! The optimiser's cancellation outcome: a checkpoint of
//! [`crate::observe`] that stopped the solve becomes the library's error.

use crate::error::Error;
use crate::observe::{Cancelled, Observer};

/// The library error of a cancelled solve.
pub fn cancelled(_: Cancelled) -> Error {
    Error::Cancelled
}

/// A checkpoint of the optimiser: `Err` (the cancelled solve's error) when
/// the observer asks the solve to stop.
pub fn checkpoint(observer: &dyn Observer) -> Result<(), Error> {
    crate::observe::checkpoint(observer).map_err(cancelled)
}
