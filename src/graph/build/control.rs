//! How a build runs: on how many threads, whom it tells how far it is, and what stops it.
//!
//! Long builds (minutes on LaFAN1-sized databases) must stay honest about their progress
//! through every stage, not only the distance stream, and a game must be able to drop one it
//! no longer needs (its `MotionDatabase` despawned or changed) without waiting for it.

use super::super::GraphError;
use std::sync::atomic::{AtomicBool, Ordering};

/// A build's threads, memory, progress callback and cancellation flag.
pub(super) struct Control<'a> {
    /// Threads the stream and the descents may use (at least 1).
    pub threads: usize,
    /// Bytes the stream's buffers may take over all threads ([`super::BuildOptions`]).
    pub stream_memory: usize,
    progress: &'a mut dyn FnMut(f32),
    cancel: &'a AtomicBool,
    /// The share of the whole build the current stage spans, as `(start, length)`.
    span: (f32, f32),
}

impl<'a> Control<'a> {
    pub(crate) fn new(
        threads: usize,
        progress: &'a mut dyn FnMut(f32),
        cancel: &'a AtomicBool,
    ) -> Self {
        Self {
            threads: usable_threads(threads),
            stream_memory: super::STREAM_MEMORY,
            progress,
            cancel,
            span: (0.0, 1.0),
        }
    }

    /// Reports `p` (0 to 1) of the whole build.
    pub(crate) fn report(&mut self, p: f32) {
        (self.progress)(p.clamp(0.0, 1.0));
    }

    /// Enters the stage spanning `from..to` of the whole build.
    pub(crate) fn stage(&mut self, from: f32, to: f32) {
        self.span = (from, to - from);
        self.report(from);
    }

    /// Reports `p` (0 to 1) of the current stage.
    pub(crate) fn within(&mut self, p: f32) {
        let (start, len) = self.span;
        self.report(start + len * p.clamp(0.0, 1.0));
    }

    /// The flag whose setting stops the build (the stream checks it between chunks).
    pub(crate) fn cancel_flag(&self) -> &'a AtomicBool {
        self.cancel
    }

    /// `Err(Cancelled)` once the flag is set.
    pub(crate) fn check(&self) -> Result<(), GraphError> {
        if self.cancel.load(Ordering::Relaxed) {
            Err(GraphError::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// The threads a build can use of the `asked`: at least one, and one on the web
/// (wasm32-unknown-unknown), where `std::thread::scope` panics at run time.
fn usable_threads(asked: usize) -> usize {
    if cfg!(target_arch = "wasm32") {
        1
    } else {
        asked.max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stage's own progress lands inside its span of the whole build.
    #[test]
    fn stages_map_into_their_span() {
        let mut seen = Vec::new();
        let cancel = AtomicBool::new(false);
        {
            let mut report = |p: f32| seen.push(p);
            let mut c = Control::new(0, &mut report, &cancel);
            assert_eq!(c.threads, 1);
            c.stage(0.5, 0.7);
            c.within(0.5);
            c.within(2.0);
            assert!(c.check().is_ok());
            cancel.store(true, Ordering::Relaxed);
            assert!(matches!(c.check(), Err(GraphError::Cancelled)));
        }
        assert_eq!(seen.len(), 3);
        assert!((seen[0] - 0.5).abs() < 1e-6 && (seen[1] - 0.6).abs() < 1e-6);
        assert!((seen[2] - 0.7).abs() < 1e-6);
    }
}
