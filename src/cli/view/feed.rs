//! How samples get from the graph to the live view without slowing the graph: each channel has a
//! fixed pool of sample slots, allocated before the run. A producer (a tap on an output port, on
//! the component's scheduler thread, or a zenoh callback) takes a free slot, copies the stamp and
//! values into it and queues it for the server's dispatcher, which returns it to the pool once sent.
//! Nothing is allocated, locked or waited for on the producer's side: when no client watches the
//! channel the sample is skipped at the cost of one atomic load, and when the pool is empty (the
//! viewer fell behind) it is dropped and counted. The same holds in simulated time: a viewer never
//! slows a run, so a simulated run shows what the viewer could take of it.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;

use crossbeam_channel::{Receiver, Sender};
use myoflow_engine::port::ElemType;
use myoflow_engine::transport::{Outbound, TransportError};
use myoflow_engine::Time;

/// Slots per channel: about a quarter of a second of a 1 kHz port, whatever its width.
pub const SLOTS_PER_CHANNEL: usize = 256;

/// One port as the live view serves it.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelInfo {
    /// The Foxglove topic, `/<component>/<port>` as in a recording.
    pub topic: String,
    pub elem: ElemType,
    pub width: usize,
}

/// One sample on its way to the dispatcher.
pub struct Slot {
    pub channel: u32,
    pub stamp_ns: u64,
    pub values: Vec<f64>,
}

/// What producers and the dispatcher share.
pub struct Feed {
    pub channels: Vec<ChannelInfo>,
    /// Per channel: the free slots (sender to return one, receiver to take one).
    pools: Vec<(Sender<Slot>, Receiver<Slot>)>,
    queued: Sender<Slot>,
    /// Per channel: how many client subscriptions watch it.
    watchers: Vec<AtomicUsize>,
    dropped: AtomicU64,
}

impl Feed {
    /// A feed for `channels`, with its slots allocated, and the receiving end of its queue.
    pub fn new(channels: Vec<ChannelInfo>) -> (Arc<Feed>, Receiver<Slot>) {
        let (queued, receiver) = crossbeam_channel::bounded(SLOTS_PER_CHANNEL * channels.len());
        let pools = channels
            .iter()
            .zip(0u32..)
            .map(|(c, channel)| {
                let (tx, rx) = crossbeam_channel::bounded(SLOTS_PER_CHANNEL);
                for _ in 0..SLOTS_PER_CHANNEL {
                    let slot = Slot {
                        channel,
                        stamp_ns: 0,
                        values: Vec::with_capacity(c.width),
                    };
                    let _ = tx.try_send(slot);
                }
                (tx, rx)
            })
            .collect();
        let watchers = channels.iter().map(|_| AtomicUsize::new(0)).collect();
        let feed = Feed {
            channels,
            pools,
            queued,
            watchers,
            dropped: AtomicU64::new(0),
        };
        (Arc::new(feed), receiver)
    }

    /// Queues one sample of `channel` if a client watches it: `fill` writes its values into the
    /// (cleared) slot, at most the channel's width of them. Never blocks or allocates.
    pub fn offer(&self, channel: u32, stamp_ns: u64, fill: impl FnOnce(&mut Vec<f64>)) {
        let k = channel as usize;
        if self.watchers[k].load(Ordering::Relaxed) == 0 {
            return;
        }
        let Ok(mut slot) = self.pools[k].1.try_recv() else {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        };
        slot.stamp_ns = stamp_ns;
        slot.values.clear();
        fill(&mut slot.values);
        if let Err(e) = self.queued.try_send(slot) {
            self.dropped.fetch_add(1, Ordering::Relaxed);
            self.give_back(e.into_inner());
        }
    }

    /// Returns a slot to its channel's pool.
    pub fn give_back(&self, slot: Slot) {
        let _ = self.pools[slot.channel as usize].0.try_send(slot);
    }

    /// One more (`true`) or one fewer watcher of `channel`; whether that was its first watcher
    /// coming or its last going.
    pub fn watch(&self, channel: u32, more: bool) -> bool {
        let w = &self.watchers[channel as usize];
        if more {
            w.fetch_add(1, Ordering::SeqCst) == 0
        } else {
            w.fetch_sub(1, Ordering::SeqCst) == 1
        }
    }

    /// Samples dropped because the server fell behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// The tap for an output port of this process: hand it to `Runtime::attach`.
    pub fn tap(self: &Arc<Feed>, channel: u32) -> Box<dyn Outbound> {
        Box::new(PortTap {
            feed: self.clone(),
            channel,
            width: self.channels[channel as usize].width,
        })
    }
}

/// An output port's tap (runs inside the component's tick).
struct PortTap {
    feed: Arc<Feed>,
    channel: u32,
    width: usize,
}

impl Outbound for PortTap {
    fn send(&mut self, t: Time, values: &[f64]) -> Result<(), TransportError> {
        let width = self.width;
        self.feed.offer(self.channel, t.as_nanos(), |out| {
            out.extend_from_slice(&values[..values.len().min(width)]);
        });
        Ok(())
    }
}

/// Counts the heap allocations of the current thread, to show that the tap allocates nothing.
#[cfg(test)]
mod counting {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    }

    struct Counting;

    fn count() {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    }

    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            count();
            unsafe { System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { System.dealloc(ptr, layout) }
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            count();
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }

    #[global_allocator]
    static GLOBAL: Counting = Counting;

    pub fn on_this_thread() -> u64 {
        ALLOCATIONS.with(Cell::get)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_channel(width: usize) -> (Arc<Feed>, Receiver<Slot>) {
        Feed::new(vec![ChannelInfo {
            topic: "/a/out".into(),
            elem: ElemType::F64,
            width,
        }])
    }

    #[test]
    fn a_channel_nobody_watches_costs_nothing_and_drops_nothing() {
        let (feed, queued) = one_channel(2);
        let mut tap = feed.tap(0);
        for k in 0..1000 {
            tap.send(Time(k), &[1.0, 2.0]).unwrap();
        }
        assert!(queued.is_empty());
        assert_eq!(feed.dropped(), 0);
    }

    #[test]
    fn a_watched_channel_queues_stamp_and_values_in_order() {
        let (feed, queued) = one_channel(2);
        assert!(feed.watch(0, true));
        let mut tap = feed.tap(0);
        tap.send(Time(5), &[1.0, 2.0]).unwrap();
        tap.send(Time(7), &[3.0, 4.0]).unwrap();
        let a = queued.try_recv().unwrap();
        let b = queued.try_recv().unwrap();
        assert_eq!((a.stamp_ns, a.values.as_slice()), (5, &[1.0, 2.0][..]));
        assert_eq!((b.stamp_ns, b.values.as_slice()), (7, &[3.0, 4.0][..]));
        assert!(!feed.watch(0, true)); // a second watcher
        assert!(!feed.watch(0, false));
        assert!(feed.watch(0, false)); // the last one gone
    }

    #[test]
    fn a_viewer_that_falls_behind_loses_samples_counted_never_blocks_the_producer() {
        let (feed, queued) = one_channel(1);
        feed.watch(0, true);
        let mut tap = feed.tap(0);
        let n = SLOTS_PER_CHANNEL as u64 + 100;
        for k in 0..n {
            tap.send(Time(k), &[k as f64]).unwrap();
        }
        assert_eq!(queued.len(), SLOTS_PER_CHANNEL);
        assert_eq!(feed.dropped(), 100);
        // Once the dispatcher gives slots back, samples flow again.
        let first = queued.try_recv().unwrap();
        assert_eq!(first.stamp_ns, 0);
        feed.give_back(first);
        tap.send(Time(n), &[0.0]).unwrap();
        assert_eq!(feed.dropped(), 100);
        assert_eq!(queued.len(), SLOTS_PER_CHANNEL);
    }

    #[test]
    fn the_tap_allocates_nothing_whether_it_queues_skips_or_drops() {
        let (feed, queued) = one_channel(8);
        let mut tap = feed.tap(0);
        let values = [0.5; 8];
        tap.send(Time(0), &values).unwrap(); // unwatched: skipped
        feed.watch(0, true);
        let before = counting::on_this_thread();
        for k in 0..4 * SLOTS_PER_CHANNEL as u64 {
            tap.send(Time(k), &values).unwrap(); // queued, then dropped once the pool is empty
            if k % 3 == 0 {
                if let Ok(slot) = queued.try_recv() {
                    feed.give_back(slot); // the dispatcher's part
                }
            }
        }
        assert_eq!(counting::on_this_thread() - before, 0);
        // The counter counts: a box allocates.
        drop(std::hint::black_box(Box::new(1u8)));
        assert_eq!(counting::on_this_thread() - before, 1);
        assert!(feed.dropped() > 0);
    }
}
