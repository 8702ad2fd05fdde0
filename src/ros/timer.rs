//! The precise timer of real-time pacing: how a step's wall-clock deadline is waited for
//! ([`Timer`]). The wait sleeps on tokio's timer to within [`FINE_WINDOW`] of the deadline, then
//! waits the rest on a timer thread of its own (an OS sleep with 1 ns timer slack, then a short
//! spin), so no runtime worker blocks ([`Timer::Precise`]); under a paused test clock
//! [`Timer::Tokio`] waits on tokio's timer alone. The [`super::driver`] loop waits with
//! `wait_until`.

use tokio::sync::oneshot;
use tokio::time::{Duration, Instant};

/// How a real-time deadline is waited for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timer {
    /// tokio's timer to within [`FINE_WINDOW`], then the precise timer thread (the node).
    Precise,
    /// tokio's timer alone (millisecond-grained; a paused test clock).
    Tokio,
}

/// How long before a deadline the coarse (tokio, millisecond-grained) sleep ends and the precise
/// wait takes over. tokio wakes a sleep up to about 2 ms after its deadline (rounded up to the
/// next millisecond, then the driver's tick), so 3 ms leaves margin.
pub const FINE_WINDOW: Duration = Duration::from_micros(3000);

/// The last part of a precise wait is a spin: an OS sleep, even with a timer slack of 1 ns,
/// wakes tens of microseconds late on a VM (a halted vCPU is woken by an interrupt), and more
/// when the machine is busy.
const SPIN: std::time::Duration = std::time::Duration::from_micros(200);

/// The precise timer: one thread of its own (`nosecap-timer`, started on first use) that waits
/// for the deadlines it is given, earliest first, and answers each on its oneshot at the
/// deadline. The thread runs with a timer slack of 1 ns (`PR_SET_TIMERSLACK`; the default 50 us
/// slack lets the kernel fire a sleep that much later to batch wake-ups), sleeps to within
/// `SPIN` of the earliest deadline, then spins. Nothing of it runs on a runtime worker, and
/// it is always there: no blocking-pool thread has to be found or started per step.
mod precise {
    use super::SPIN;
    use std::collections::BinaryHeap;
    use std::sync::mpsc;
    use std::sync::OnceLock;
    use std::time::Instant;
    use tokio::sync::oneshot;

    /// A deadline and who to tell (ordered earliest first in a max-heap).
    struct Wait(Instant, oneshot::Sender<()>);

    impl PartialEq for Wait {
        fn eq(&self, o: &Self) -> bool {
            self.0 == o.0
        }
    }
    impl Eq for Wait {}
    impl PartialOrd for Wait {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Wait {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            o.0.cmp(&self.0)
        }
    }

    fn thread() -> Option<&'static mpsc::Sender<Wait>> {
        static TX: OnceLock<Option<mpsc::Sender<Wait>>> = OnceLock::new();
        TX.get_or_init(|| {
            let (tx, rx) = mpsc::channel::<Wait>();
            std::thread::Builder::new()
                .name("nosecap-timer".into())
                .spawn(move || run(rx))
                .ok()
                .map(|_| tx)
        })
        .as_ref()
    }

    fn run(rx: mpsc::Receiver<Wait>) {
        #[cfg(target_os = "linux")]
        // SAFETY: PR_SET_TIMERSLACK takes an unsigned long and touches no memory.
        unsafe {
            libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0);
        }
        let mut waits: BinaryHeap<Wait> = BinaryHeap::new();
        loop {
            // Sleep (taking new requests) until the earliest wait's spin starts.
            let got = match waits.peek().map(|w| w.0) {
                None => rx.recv().map_err(|_| mpsc::RecvTimeoutError::Disconnected),
                Some(t) => match (t.checked_sub(SPIN)).filter(|s| *s > Instant::now()) {
                    Some(s) => rx.recv_timeout(s - Instant::now()),
                    None => Err(mpsc::RecvTimeoutError::Timeout),
                },
            };
            match got {
                Ok(w) => {
                    waits.push(w);
                    continue;
                }
                Err(mpsc::RecvTimeoutError::Disconnected) if waits.is_empty() => return,
                Err(_) => {}
            }
            let Some(t) = waits.peek().map(|w| w.0) else {
                continue;
            };
            if t.checked_sub(SPIN).is_some_and(|s| s > Instant::now()) {
                continue;
            }
            while Instant::now() < t {
                std::hint::spin_loop();
            }
            while waits.peek().is_some_and(|w| w.0 <= Instant::now()) {
                if let Some(Wait(_, tx)) = waits.pop() {
                    let _ = tx.send(());
                }
            }
        }
    }

    /// Resolves at `deadline`, the thread spinning its last `SPIN` (at once if the timer
    /// thread could not be started: the wait is then as precise as tokio's timer, which the
    /// caller has already slept on).
    pub fn at(deadline: Instant) -> oneshot::Receiver<()> {
        let (tx, rx) = oneshot::channel();
        match thread() {
            Some(t) => {
                if let Err(mpsc::SendError(Wait(_, tx))) = t.send(Wait(deadline, tx)) {
                    let _ = tx.send(());
                }
            }
            None => {
                let _ = tx.send(());
            }
        }
        rx
    }
}

/// A precise wait in progress: its deadline and the timer thread's answer (kept across loop
/// turns, so an input arriving during the wait does not start another).
pub(super) type Waiting = Option<(Instant, oneshot::Receiver<()>)>;

/// Wait for `deadline` by `timer`, reusing the wait in `slot` if it is for the same deadline.
pub(super) async fn wait_until(deadline: Instant, timer: Timer, slot: &mut Waiting) {
    if timer == Timer::Tokio {
        tokio::time::sleep_until(deadline).await;
        return;
    }
    if slot.as_ref().map(|s| s.0) != Some(deadline) {
        if let Some(coarse) = deadline.checked_sub(FINE_WINDOW) {
            if coarse > Instant::now() {
                tokio::time::sleep_until(coarse).await;
            }
        }
        if Instant::now() >= deadline {
            return;
        }
        *slot = Some((deadline, precise::at(deadline.into_std())));
    }
    if let Some((_, rx)) = slot.as_mut() {
        let _ = rx.await;
    }
    *slot = None;
}
