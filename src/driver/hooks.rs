//! Test hooks: failures caused on purpose at a chosen step (RELIABILITY.md).

/// Test hooks, read from the environment: each stands for a failure that
/// is hard to cause on purpose at a chosen moment (RELIABILITY.md lists
/// them). Steps count from 1, ranks from 0.
#[derive(Debug, Default)]
pub struct Hooks {
    /// POROCONTACT_STOP_AFTER_STEP=N: rank 0 sends itself SIGTERM during
    /// step N, exactly as a user or a batch system would.
    pub stop_in_step: Option<usize>,
    /// POROCONTACT_INJECT_NAN=RANK:STEP: a NaN in that rank's residual in
    /// that step.
    pub nan: Option<(usize, usize)>,
    /// POROCONTACT_INJECT_FAILURE=RANK:STEP: that rank's outputs of that
    /// step fail (an error on one rank only).
    pub failure: Option<(usize, usize)>,
    /// POROCONTACT_INJECT_ABORT=RANK:STEP: that rank dies in that step
    /// (abort), as it does when an allocation fails.
    pub abort: Option<(usize, usize)>,
    /// POROCONTACT_REJECT_STEP=N: the first solve of step N is treated as a
    /// failed Newton solve on every rank, so the step is cut and retried
    /// (a step cut where it is wanted, with no change to the solver). For
    /// scheduled stages only: in an adaptive stage TS has accepted the step
    /// and cuts its own.
    pub reject_step: Option<usize>,
}

impl Hooks {
    pub fn from_env() -> Result<Hooks, String> {
        let rank_step = |name: &str| -> Result<Option<(usize, usize)>, String> {
            let Ok(v) = std::env::var(name) else { return Ok(None) };
            let parsed = v.split_once(':').and_then(|(r, s)| Some((r.trim().parse().ok()?, s.trim().parse().ok()?)));
            parsed.map(Some).ok_or(format!("{name} = \"{v}\" is not allowed: must be RANK:STEP, e.g. 1:3"))
        };
        let step = |name: &str| -> Result<Option<usize>, String> {
            match std::env::var(name) {
                Err(_) => Ok(None),
                Ok(v) => v.trim().parse().ok().filter(|&n: &usize| n >= 1).map(Some).ok_or(format!("{name} = \"{v}\" is not allowed: must be a step number >= 1")),
            }
        };
        Ok(Hooks {
            stop_in_step: step("POROCONTACT_STOP_AFTER_STEP")?,
            reject_step: step("POROCONTACT_REJECT_STEP")?,
            nan: rank_step("POROCONTACT_INJECT_NAN")?,
            failure: rank_step("POROCONTACT_INJECT_FAILURE")?,
            abort: rank_step("POROCONTACT_INJECT_ABORT")?,
        })
    }
}
