//! The checks `run` makes before it allocates anything, in one place, so that `validate` makes
//! exactly the same ones and its verdict is `run`'s: the point loads land on the lattice, a
//! requested field is not too large, and the cost estimate is within the limits (or, forced,
//! within the memory the machine has).

use super::AppError;
use crate::coarse_graining::check_field;
use crate::engine::{check_point_loads, PropagationError};
use crate::limits::{check_available, check_cost, estimate, CostEstimate, LimitsError};
use crate::scenario::Valid;

/// What [`preflight`] found for a scenario that `run --force` would start.
#[derive(Debug)]
pub struct Preflight {
    /// The cost estimate.
    pub estimate: CostEstimate,
    /// Why `run` refuses it without `--force`, if it does.
    pub refusal: Option<LimitsError>,
}

/// Every check of a scenario `run` makes before it runs it (hard refusals first: the point
/// loads, the field's size; then the cost). `validate` calls the same function.
pub fn preflight(sc: &Valid) -> Result<Preflight, PropagationError> {
    check_point_loads(sc)?;
    check_field(sc)?;
    let refusal = check_cost(sc).err();
    Ok(Preflight {
        estimate: estimate(sc),
        refusal,
    })
}

impl Preflight {
    /// Admit the run: without `force` the cost refusal, with it the check that the estimated
    /// peak memory fits in the memory available (a forced run fails cleanly here instead of
    /// aborting on a failed allocation later).
    pub fn admit(self, force: bool) -> Result<CostEstimate, AppError> {
        match self.refusal {
            Some(r) if !force => Err(r.into()),
            _ => {
                check_available(&self.estimate)?;
                Ok(self.estimate)
            }
        }
    }
}
