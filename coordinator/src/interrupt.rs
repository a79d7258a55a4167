//! SIGINT (Ctrl-C), SIGTERM and SIGHUP stop a run cleanly at once, whichever
//! call is in flight: the step is abandoned, the log and the outputs are
//! finished, the servers are stopped without waiting on them, and the exit
//! code says which signal it was (128 + its number).

use std::future::Future;
use tokio::signal::unix::{signal, SignalKind};

/// A signal that stops a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stopped {
    Int,
    Term,
    Hup,
}

impl Stopped {
    pub fn name(self) -> &'static str {
        match self {
            Stopped::Int => "SIGINT",
            Stopped::Term => "SIGTERM",
            Stopped::Hup => "SIGHUP",
        }
    }
    /// The shell's convention: 128 + the signal's number.
    pub fn exit_code(self) -> i32 {
        128 + match self {
            Stopped::Int => 2,
            Stopped::Term => 15,
            Stopped::Hup => 1,
        }
    }
}

/// The run's watch on the signals: clones share it, so the loop's steps and
/// the run around them are stopped by the same signal.
#[derive(Clone)]
pub struct Interrupt {
    rx: tokio::sync::watch::Receiver<Option<Stopped>>,
}

impl Interrupt {
    /// Starts watching (a task on the current runtime).
    pub fn new() -> Self {
        let (mut int, mut term, mut hup) =
            (signal(SignalKind::interrupt()).expect("SIGINT handler"), signal(SignalKind::terminate()).expect("SIGTERM handler"), signal(SignalKind::hangup()).expect("SIGHUP handler"));
        let (tx, rx) = tokio::sync::watch::channel(None);
        tokio::spawn(async move {
            let s = tokio::select! {
                _ = int.recv() => Stopped::Int,
                _ = term.recv() => Stopped::Term,
                _ = hup.recv() => Stopped::Hup,
            };
            let _ = tx.send(Some(s));
        });
        Interrupt { rx }
    }

    /// The signal that stopped the run, if one has.
    pub fn caught(&self) -> Option<Stopped> {
        *self.rx.borrow()
    }

    /// `work`'s result, or None if a signal came first (or had already).
    pub async fn guard<T>(&mut self, work: impl Future<Output = T>) -> Option<T> {
        if self.caught().is_some() {
            return None;
        }
        let mut rx = self.rx.clone();
        tokio::select! {
            r = work => Some(r),
            _ = rx.wait_for(|s| s.is_some()) => None,
        }
    }
}

impl Default for Interrupt {
    fn default() -> Self {
        Self::new()
    }
}
