//! Stopping a shard cleanly on SIGINT, SIGTERM or SIGHUP (Ctrl-C, `scancel`,
//! a preempted Slurm job, a Kubernetes pod being deleted).
//!
//! The first signal stops new runs from starting and passes SIGTERM to the
//! explorations running; their results are dropped, so that the shard's next
//! start runs them again.

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::{Arc, Mutex};

use rustix::process::{kill_process, Pid, Signal};
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// Whether the shard was told to stop, and the explorations to pass it to.
#[derive(Debug, Default)]
pub struct Interrupt {
    /// The signal received, 0 for none.
    signal: AtomicI32,
    /// Process ids of the explorations running.
    running: Mutex<BTreeSet<u32>>,
}

impl Interrupt {
    /// An interrupt that no signal sets (tests, library use).
    pub fn new() -> Arc<Interrupt> {
        Arc::new(Interrupt::default())
    }

    /// An interrupt set by SIGINT, SIGTERM and SIGHUP, from a thread of its own.
    pub fn on_signals() -> std::io::Result<Arc<Interrupt>> {
        let interrupt = Interrupt::new();
        let mut signals = Signals::new([SIGINT, SIGTERM, SIGHUP])?;
        let handle = interrupt.clone();
        std::thread::spawn(move || {
            for sig in signals.forever() {
                handle.stop(sig);
            }
        });
        Ok(interrupt)
    }

    /// Stop: no new run, SIGTERM to the running ones.
    pub fn stop(&self, signal: i32) {
        let _ = self
            .signal
            .compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst);
        let running = self.running.lock().unwrap_or_else(|e| e.into_inner());
        for &pid in running.iter() {
            // An exploration that has just exited and been reaped may still
            // be listed for a moment; its pid is not reused that fast.
            if let Some(pid) = Pid::from_raw(pid as i32) {
                let _ = kill_process(pid, Signal::TERM);
            }
        }
    }

    /// The signal that stopped the shard, if one did.
    pub fn signal(&self) -> Option<i32> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s),
        }
    }

    /// Note a started exploration; `false` (and nothing noted) if the shard
    /// is stopping, in which case the caller kills it.
    pub fn started(&self, pid: u32) -> bool {
        let mut running = self.running.lock().unwrap_or_else(|e| e.into_inner());
        if self.signal().is_some() {
            return false;
        }
        running.insert(pid);
        true
    }

    /// Note an exploration that has exited.
    pub fn ended(&self, pid: u32) {
        let mut running = self.running.lock().unwrap_or_else(|e| e.into_inner());
        running.remove(&pid);
    }
}
