//! Ctrl-C and SIGTERM stop a run cleanly: the step in flight is abandoned,
//! the log and the outputs are finished, the servers shut down.

use std::future::Future;
use std::pin::Pin;

pub struct Interrupt {
    signal: Pin<Box<dyn Future<Output = ()>>>,
}

impl Interrupt {
    pub fn new() -> Self {
        let signal = Box::pin(async {
            let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).expect("SIGTERM handler");
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {},
                _ = term.recv() => {},
            }
        });
        Interrupt { signal }
    }

    /// `work`'s result, or None if a signal came first.
    pub async fn guard<T>(&mut self, work: impl Future<Output = T>) -> Option<T> {
        tokio::select! {
            r = work => Some(r),
            _ = &mut self.signal => None,
        }
    }
}

impl Default for Interrupt {
    fn default() -> Self {
        Self::new()
    }
}
