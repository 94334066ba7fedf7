//! A bounded queue from a device thread to its consumer that never blocks either side: when
//! full, the oldest item is dropped and counted. Must not touch: devices, parsing, files.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

struct Inner<T> {
    queue: VecDeque<T>,
    dropped: u64,
}

struct Shared<T> {
    inner: Mutex<Inner<T>>,
    ready: Condvar,
    capacity: usize,
    closed: AtomicBool,
}

impl<T> Shared<T> {
    /// The lock, also after a panic elsewhere (the queue itself is always consistent).
    fn lock(&self) -> MutexGuard<'_, Inner<T>> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The producing end (held by the device thread).
pub struct Sender<T> {
    shared: Arc<Shared<T>>,
}

/// The consuming end (held by the render loop or a command).
pub struct Receiver<T> {
    shared: Arc<Shared<T>>,
}

/// A queue holding at most `capacity` items (at least 1).
pub fn bounded<T>(capacity: usize) -> (Sender<T>, Receiver<T>) {
    let shared = Arc::new(Shared {
        inner: Mutex::new(Inner {
            queue: VecDeque::with_capacity(capacity.max(1)),
            dropped: 0,
        }),
        ready: Condvar::new(),
        capacity: capacity.max(1),
        closed: AtomicBool::new(false),
    });
    (
        Sender {
            shared: shared.clone(),
        },
        Receiver { shared },
    )
}

impl<T> Sender<T> {
    /// Queues `item`; when the queue is full the oldest item is dropped (and counted).
    pub fn push(&self, item: T) {
        let mut inner = self.shared.lock();
        if inner.queue.len() >= self.shared.capacity {
            inner.queue.pop_front();
            inner.dropped += 1;
        }
        inner.queue.push_back(item);
        drop(inner);
        self.shared.ready.notify_one();
    }
}

impl<T> Drop for Sender<T> {
    fn drop(&mut self) {
        self.shared.closed.store(true, Ordering::Release);
        self.shared.ready.notify_all();
    }
}

impl<T> Receiver<T> {
    /// The oldest queued item, if any; never waits.
    pub fn try_recv(&self) -> Option<T> {
        self.shared.lock().queue.pop_front()
    }

    /// Moves every queued item to `out`, oldest first; never waits.
    pub fn drain_into(&self, out: &mut Vec<T>) {
        out.extend(self.shared.lock().queue.drain(..));
    }

    /// Moves every queued item to `out` through `f` (which may drop it), oldest first.
    pub fn drain_map_into<U>(&self, out: &mut Vec<U>, f: impl FnMut(T) -> Option<U>) {
        out.extend(self.shared.lock().queue.drain(..).filter_map(f));
    }

    /// The oldest item, waiting at most `timeout` for one. `None` on timeout or when the
    /// sender is gone and the queue is empty.
    pub fn recv_timeout(&self, timeout: Duration) -> Option<T> {
        let inner = self.shared.lock();
        let (mut inner, _) = self
            .shared
            .ready
            .wait_timeout_while(inner, timeout, |i| {
                i.queue.is_empty() && !self.shared.closed.load(Ordering::Acquire)
            })
            .unwrap_or_else(|e| e.into_inner());
        inner.queue.pop_front()
    }

    /// How many items were dropped because the consumer fell behind.
    pub fn dropped(&self) -> u64 {
        self.shared.lock().dropped
    }

    /// True once the sender is gone (queued items may remain).
    pub fn is_closed(&self) -> bool {
        self.shared.closed.load(Ordering::Acquire)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drops_the_oldest_when_full_and_counts() {
        let (tx, rx) = bounded(3);
        for i in 0..5 {
            tx.push(i);
        }
        let mut out = Vec::new();
        rx.drain_into(&mut out);
        assert_eq!(out, vec![2, 3, 4]);
        assert_eq!(rx.dropped(), 2);
        assert_eq!(rx.try_recv(), None);
    }

    #[test]
    fn recv_wakes_on_push_and_on_close() {
        let (tx, rx) = bounded::<u32>(4);
        let h = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(20));
            tx.push(7);
        });
        assert_eq!(rx.recv_timeout(Duration::from_secs(5)), Some(7));
        h.join().unwrap();
        assert!(rx.is_closed());
        assert_eq!(rx.recv_timeout(Duration::from_secs(5)), None);
    }
}
