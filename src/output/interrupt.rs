//! Ctrl-C, SIGTERM and SIGHUP: the flag their handler sets, the exit code they give, and
//! the observer that stops a run when one came.

use anyhow::{Context, Result};
use skyform::sim::{Observer, SimError, StepView};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The terminating signal received (0: none yet).
static SIGNAL: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

fn signal_flag() -> &'static Arc<AtomicUsize> {
    SIGNAL.get_or_init(|| Arc::new(AtomicUsize::new(0)))
}

/// The signals that stop a run cleanly: Ctrl-C, and SIGTERM and SIGHUP (what `timeout`,
/// `kill`, Slurm, Kubernetes and a closed terminal send).
#[cfg(unix)]
const TERMINATING: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];
#[cfg(not(unix))]
const TERMINATING: [i32; 2] = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM];

/// Makes Ctrl-C, SIGTERM and SIGHUP set a flag that [`Interrupt`] turns into a clean stop
/// (the partial directory removed, exit 128 + the signal's number). On failure the caller
/// says so: the signal then kills the process (the partial directory's name still says
/// it is not a result, and the next run removes it).
pub fn install_interrupt_handler() -> Result<()> {
    for sig in TERMINATING {
        signal_hook::flag::register_usize(sig, Arc::clone(signal_flag()), sig as usize)
            .with_context(|| {
                format!(
                    "cannot install the handler of signal {sig}; it will kill skyform and \
                     leave its hidden .partial directory behind"
                )
            })?;
    }
    Ok(())
}

/// Whether Ctrl-C, SIGTERM or SIGHUP was received.
pub fn interrupted() -> bool {
    signal_flag().load(Ordering::SeqCst) != 0
}

/// The exit code of a process stopped by signal `sig`: 128 + its number, as a shell
/// reports it (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP).
fn exit_code_of(sig: usize) -> u8 {
    u8::try_from(128 + sig).unwrap_or(crate::exit::INTERRUPTED)
}

/// The exit code of the signal received ([`crate::exit::INTERRUPTED`] if none).
pub fn interrupt_code() -> u8 {
    match signal_flag().load(Ordering::SeqCst) {
        0 => crate::exit::INTERRUPTED,
        sig => exit_code_of(sig),
    }
}

/// Stops the run when Ctrl-C was pressed.
pub struct Interrupt;

impl Observer for Interrupt {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if step.step.is_multiple_of(256) && interrupted() {
            return Err(SimError::Interrupted);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signal_exits_with_128_plus_its_number() {
        assert_eq!(exit_code_of(2), 130);
        assert_eq!(exit_code_of(15), 143);
        assert_eq!(exit_code_of(1), 129);
        assert_eq!(exit_code_of(500), crate::exit::INTERRUPTED);
    }
}
