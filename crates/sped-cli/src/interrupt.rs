//! Ctrl-C and a batch system's SIGTERM (sent at the end of a job's time):
//! the run stops at the end of the step it is in, writes its checkpoint
//! and histories, says how to resume and exits with 128 + the signal's
//! number (130 for SIGINT, 143 for SIGTERM, as a shell reports a process
//! the signal ended). A second signal ends the process at once, with the
//! same code.

use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Exit code: stopped by SIGINT (Ctrl-C) at the end of a step; the
/// checkpoint written there resumes the run.
pub const EXIT_SIGINT: u8 = 128 + SIGINT as u8;
/// Exit code: stopped by SIGTERM at the end of a step; the checkpoint
/// written there resumes the run.
pub const EXIT_SIGTERM: u8 = 128 + SIGTERM as u8;

/// The flag a signal raises, for [`sped::prelude::Simulation::interrupt_on`].
#[derive(Clone, Debug)]
pub struct Interrupt {
    /// Raised by the first SIGINT or SIGTERM.
    pub flag: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Install the handlers of SIGINT and SIGTERM.
    pub fn install() -> std::io::Result<Self> {
        let flag = Arc::new(AtomicBool::new(false));
        let signal = Arc::new(AtomicUsize::new(0));
        for sig in [SIGINT, SIGTERM] {
            // (The shutdown first: armed only once the flag is raised, it
            // ends the process on the second signal.)
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, flag.clone())?;
            signal_hook::flag::register_usize(sig, signal.clone(), sig as usize)?;
            signal_hook::flag::register(sig, flag.clone())?;
        }
        Ok(Self { flag, signal })
    }

    /// A flag no signal raises (where the handlers could not be installed).
    pub fn none() -> Self {
        Self { flag: Arc::new(AtomicBool::new(false)), signal: Arc::new(AtomicUsize::new(0)) }
    }

    /// The signal that raised the flag: its name and the exit code it
    /// gives.
    pub fn received(&self) -> (&'static str, u8) {
        match self.signal.load(Ordering::SeqCst) as i32 {
            SIGTERM => ("SIGTERM", EXIT_SIGTERM),
            _ => ("SIGINT", EXIT_SIGINT),
        }
    }
}
