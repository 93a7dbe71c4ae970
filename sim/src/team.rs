//! A barrier for a small team of threads that meet twice per time step.
//!
//! A step of the Couette bench takes ~70 µs on two threads; a rayon pass boundary where a
//! worker has gone to sleep costs about as much to wake it. Members of a team therefore spin
//! for a short while (the partner is normally a few µs away), then yield (an overloaded
//! machine: the partner may be waiting for this very core), then sleep on a condition
//! variable (the partner has been descheduled for long), so that a loaded machine degrades
//! to ordinary blocking instead of burning its cores.
//!
//! The barrier also carries one `f64` per member to the others (the largest displacement
//! of each member's particles), so that every member takes the same decision after it.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// How long a member spins, then yields, before it sleeps.
#[derive(Debug, Clone, Copy)]
pub struct Patience {
    pub spin: Duration,
    pub yield_for: Duration,
}

impl Default for Patience {
    fn default() -> Self {
        Patience {
            spin: Duration::from_micros(50),
            yield_for: Duration::from_micros(500),
        }
    }
}

/// A reusable barrier for `members` threads with a max-reduction of one value each.
pub struct SpinBarrier {
    members: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
    values: Vec<AtomicU64>,
    poisoned: AtomicBool,
    patience: Patience,
    /// Waits that outlasted the spin (a member was late by more than `patience.spin`).
    slow: AtomicUsize,
}

impl SpinBarrier {
    pub fn new(members: usize, patience: Patience) -> Self {
        assert!(members > 0, "a team has at least one member");
        SpinBarrier {
            members,
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
            values: (0..members).map(|_| AtomicU64::new(0)).collect(),
            poisoned: AtomicBool::new(false),
            patience,
            slow: AtomicUsize::new(0),
        }
    }

    /// Waits until every member has arrived; returns the largest of the values the members
    /// passed (NaN ignored, as `f64::max` does), the same for every member.
    ///
    /// Panics if another member panicked (see [`SpinBarrier::poison`]) instead of waiting
    /// for ever.
    pub fn wait_max(&self, member: usize, value: f64) -> f64 {
        self.values[member].store(value.to_bits(), Ordering::Relaxed);
        self.wait();
        // Every store above happened before its member's arrival, which happened before
        // the release of this generation: all values are visible here.
        let mut worst: f64 = 0.0;
        for v in &self.values {
            worst = worst.max(f64::from_bits(v.load(Ordering::Relaxed)));
        }
        // The values must not be overwritten (by a fast member's next call) before every
        // member has read them: the caller's next `wait` separates them, and the stepper
        // always meets again before it calls `wait_max` again.
        worst
    }

    /// Waits until every member has arrived.
    pub fn wait(&self) {
        let gen = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.members {
            self.arrived.store(0, Ordering::Relaxed);
            // SeqCst with the sleepers' SeqCst increment: either a sleeper sees the new
            // generation before it sleeps, or this thread sees the sleeper and wakes it.
            self.generation.store(gen.wrapping_add(1), Ordering::SeqCst);
            if self.sleepers.load(Ordering::SeqCst) > 0 {
                let _g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
                self.wake.notify_all();
            }
            return;
        }
        let released = || self.generation.load(Ordering::Acquire) != gen;
        let start = Instant::now();
        let mut spins = 0u32;
        loop {
            if released() {
                return;
            }
            self.check_poison();
            spins = spins.wrapping_add(1);
            if spins % 64 == 0 && start.elapsed() >= self.patience.spin {
                break;
            }
            std::hint::spin_loop();
        }
        self.slow.fetch_add(1, Ordering::Relaxed);
        loop {
            if released() {
                return;
            }
            self.check_poison();
            if start.elapsed() >= self.patience.spin + self.patience.yield_for {
                break;
            }
            std::thread::yield_now();
        }
        let mut g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
        self.sleepers.fetch_add(1, Ordering::SeqCst);
        while self.generation.load(Ordering::SeqCst) == gen && !self.poisoned.load(Ordering::SeqCst)
        {
            g = self.wake.wait(g).unwrap_or_else(|e| e.into_inner());
        }
        self.sleepers.fetch_sub(1, Ordering::SeqCst);
        drop(g);
        self.check_poison();
    }

    /// Waits so far that outlasted the spin: the team's threads did not all have a core.
    pub fn slow_waits(&self) -> usize {
        self.slow.load(Ordering::Relaxed)
    }

    /// Marks the team as broken (a member panicked) and wakes everyone, who then panic in
    /// `wait` rather than wait for a member that will never come.
    pub fn poison(&self) {
        self.poisoned.store(true, Ordering::SeqCst);
        let _g = self.lock.lock().unwrap_or_else(|e| e.into_inner());
        self.wake.notify_all();
    }

    fn check_poison(&self) {
        if self.poisoned.load(Ordering::Relaxed) {
            panic!("a member of the stepper's thread team panicked");
        }
    }
}

/// Poisons the barrier if its member unwinds, so that the others do not wait for ever.
pub struct PoisonOnPanic<'a>(pub &'a SpinBarrier);

impl Drop for PoisonOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.poison();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    /// Every member sees every other member's work of a round, in spin, yield and sleep
    /// regimes: a barrier that lets a member through early fails the count check.
    fn rounds(members: usize, patience: Patience, rounds: usize) {
        let barrier = SpinBarrier::new(members, patience);
        let counter = AtomicU64::new(0);
        std::thread::scope(|s| {
            for m in 0..members {
                let (barrier, counter) = (&barrier, &counter);
                s.spawn(move || {
                    for r in 0..rounds {
                        counter.fetch_add(1, Ordering::Relaxed);
                        if m == r % members && r % 7 == 0 {
                            // A late member: the others must wait, whichever regime.
                            std::thread::sleep(Duration::from_micros(300));
                        }
                        let worst = barrier.wait_max(m, (r * members + m) as f64);
                        assert_eq!(worst, (r * members + members - 1) as f64);
                        assert_eq!(
                            counter.load(Ordering::Relaxed),
                            ((r + 1) * members) as u64,
                            "member {m} passed round {r} early"
                        );
                        barrier.wait();
                    }
                });
            }
        });
    }

    #[test]
    fn spinning_members_meet() {
        rounds(3, Patience::default(), 300);
    }

    #[test]
    fn yielding_members_meet() {
        let p = Patience {
            spin: Duration::ZERO,
            yield_for: Duration::from_millis(10),
        };
        rounds(3, p, 200);
    }

    #[test]
    fn sleeping_members_meet() {
        let p = Patience {
            spin: Duration::ZERO,
            yield_for: Duration::ZERO,
        };
        rounds(4, p, 200);
    }

    #[test]
    fn a_panicking_member_releases_the_others() {
        let barrier = SpinBarrier::new(2, Patience::default());
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            std::thread::scope(|s| {
                let b = &barrier;
                s.spawn(move || {
                    let _p = PoisonOnPanic(b);
                    panic!("planted");
                });
                let _p = PoisonOnPanic(b);
                b.wait();
            })
        }));
        assert!(r.is_err(), "the waiting member must not wait for ever");
    }
}
