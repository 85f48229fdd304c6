//! The split's synchronisation: a spinning barrier for its two threads, and
//! the guard that turns one thread's panic into the other's instead of a
//! hang.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// A barrier for two threads that spins (then yields, on a busy machine)
/// instead of sleeping: a step here lasts tens of microseconds.
pub(super) struct SpinBarrier {
    arrived: AtomicUsize,
    generation: AtomicUsize,
    /// Set when the other thread panicked: waiting would never end.
    broken: AtomicBool,
}

impl SpinBarrier {
    pub(super) fn new() -> Self {
        SpinBarrier {
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
            broken: AtomicBool::new(false),
        }
    }

    /// Returns once both threads have called it.
    pub(super) fn wait(&self) {
        let g = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) == 1 {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == g {
            self.check();
            spins = pause(spins);
        }
    }

    /// Panics if the other thread did (waiting would never end).
    fn check(&self) {
        if self.broken.load(Ordering::Acquire) {
            // a bug, not bad input: pass the other thread's panic on
            panic!("the other thread of the two-thread split panicked");
        }
    }
}

/// One round of a wait: spin a while, then yield (on a busy machine).
#[inline]
fn pause(spins: u32) -> u32 {
    if spins < 4096 {
        std::hint::spin_loop();
    } else {
        std::thread::yield_now();
    }
    spins.saturating_add(1)
}

/// Takes a lock, passing a poisoned one on (the other thread panicked;
/// the barrier reports that).
pub(super) fn lock<T>(l: &Mutex<T>) -> MutexGuard<'_, T> {
    l.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Marks the barrier broken if its thread unwinds, so that the other one
/// stops waiting for it.
pub(super) struct BreakOnPanic<'a>(pub(super) &'a SpinBarrier);

impl Drop for BreakOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.broken.store(true, Ordering::Release);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{BreakOnPanic, SpinBarrier};

    #[test]
    #[should_panic(expected = "other thread of the two-thread split panicked")]
    fn a_dead_helper_turns_the_wait_into_a_panic_not_a_hang() {
        let b = SpinBarrier::new();
        std::thread::scope(|s| {
            let helper = s.spawn(|| {
                let _guard = BreakOnPanic(&b);
                panic!("helper bug");
            });
            assert!(helper.join().is_err());
        });
        b.wait();
    }
}
