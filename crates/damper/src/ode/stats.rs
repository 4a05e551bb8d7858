//! What an integration did: the step and evaluation counts of [`SolverStats`]. A module of
//! its own, below everything else: [`crate::error::SimError`] carries the counts of a run
//! that stopped, and every solver reports them.

/// What the integrator did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts (error test or Newton failures).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jac_evals: u64,
    /// LU factorisations of the iteration matrix.
    pub lu_factorizations: u64,
    /// Rejected attempts over which a switching function of the system changed sign (a kink
    /// inside the step; counted by the native Rosenbrock methods).
    pub rejected_at_kinks: u64,
    /// Step attempts shortened to a kink located on a rejected attempt's dense output
    /// ([`crate::ode::SolverOptions::kink_events`]).
    pub kink_retries: u64,
    /// Of those, the retries rejected in their turn.
    pub kink_retries_rejected: u64,
    /// Kinks located in the first 1 % of a rejected attempt (a switching function at zero at
    /// the step start), left to the error controller instead of a retry.
    pub kinks_at_start: u64,
}
