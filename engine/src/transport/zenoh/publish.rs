//! The producer end of a cross-host link: an [`Outbound`] that numbers an output's samples and
//! publishes them on zenoh in the format of [`super::wire`].

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{SystemTime, UNIX_EPOCH};

use zenoh::matching::MatchingListener;
use zenoh::pubsub::Publisher;
use zenoh::qos::CongestionControl;
use zenoh::{Session, Wait};

use super::wire::{self, Kind};
use crate::time::Time;
use crate::transport::{NetworkError, Outbound, Topic, TransportError};

/// Nanoseconds since the UNIX epoch on this machine's clock.
pub fn unix_now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The publishing side of one output, shared by its [`ZenohOutbound`] and the host, which declares
/// the zenoh publisher at start, once the clock (and so the congestion policy) is known.
pub struct TopicOut {
    pub topic: Topic,
    publisher: OnceLock<Publisher<'static>>,
    listener: OnceLock<MatchingListener<()>>,
    /// Some subscriber (another host, `myoflow echo`) listens.
    matching: Arc<AtomicBool>,
    sim: AtomicBool,
    pub sent: AtomicU64,
    pub failed: AtomicU64,
}

impl TopicOut {
    pub fn new(topic: Topic) -> Arc<TopicOut> {
        Arc::new(TopicOut {
            topic,
            publisher: OnceLock::new(),
            listener: OnceLock::new(),
            matching: Arc::new(AtomicBool::new(false)),
            sim: AtomicBool::new(false),
            sent: AtomicU64::new(0),
            failed: AtomicU64::new(0),
        })
    }

    /// Declares the zenoh publisher. In simulated time a full queue blocks (nothing may be lost, or
    /// the run would not be deterministic); in wall-clock time it drops, so a tick never waits.
    pub fn declare(&self, session: &Session, sim: bool, express: bool) -> Result<(), NetworkError> {
        let declare_err = |e: zenoh::Error| NetworkError::Declare {
            key: self.topic.key.clone(),
            message: e.to_string(),
        };
        let publisher = session
            .declare_publisher(self.topic.key.clone())
            .congestion_control(if sim {
                CongestionControl::Block
            } else {
                CongestionControl::Drop
            })
            .express(express)
            .wait()
            .map_err(declare_err)?;
        let flag = self.matching.clone();
        let listener = publisher
            .matching_listener()
            .callback(move |s| flag.store(s.matching(), Ordering::Relaxed))
            .wait()
            .map_err(declare_err)?;
        if let Ok(s) = publisher.matching_status().wait() {
            self.matching.fetch_or(s.matching(), Ordering::Relaxed);
        }
        self.sim.store(sim, Ordering::Relaxed);
        let _ = self.publisher.set(publisher);
        let _ = self.listener.set(listener);
        Ok(())
    }

    pub fn is_matched(&self) -> bool {
        self.matching.load(Ordering::Relaxed)
    }

    fn put(&self, payload: Vec<u8>) -> bool {
        let Some(p) = self.publisher.get() else {
            return false;
        };
        match p.put(payload).wait() {
            Ok(()) => true,
            Err(e) => {
                if self.failed.fetch_add(1, Ordering::Relaxed) == 0 {
                    tracing::warn!(key = %self.topic.key, "zenoh refused a sample: {e}; further failures are counted in the run summary");
                }
                false
            }
        }
    }
}

/// The producer end: numbers the output's samples and publishes them.
pub struct ZenohOutbound {
    out: Arc<TopicOut>,
    seq: u64,
    last_mark: Time,
    ended: bool,
}

impl ZenohOutbound {
    pub fn new(out: Arc<TopicOut>) -> ZenohOutbound {
        ZenohOutbound {
            out,
            seq: 0,
            last_mark: Time::ZERO,
            ended: false,
        }
    }
    /// Publishing an output nobody reads (outside a link) is skipped.
    fn wanted(&self) -> bool {
        self.out.topic.linked || self.out.is_matched()
    }
    fn mark(&mut self, kind: Kind, t: Time) {
        let mut buf = Vec::with_capacity(wire::HEADER_LEN);
        wire::encode_mark(
            &mut buf,
            kind,
            self.out.topic.ty.elem,
            t,
            self.seq,
            unix_now_ns(),
        );
        self.out.put(buf);
    }
}

impl Outbound for ZenohOutbound {
    fn send(&mut self, t: Time, values: &[f64]) -> Result<(), TransportError> {
        let seq = self.seq;
        self.seq += 1;
        if !self.wanted() {
            return Ok(());
        }
        let sent = unix_now_ns();
        // zenoh takes the payload by value: this buffer is the one allocation per sample.
        let mut buf = Vec::with_capacity(wire::sample_len(values.len()));
        wire::encode_sample(&mut buf, self.out.topic.ty.elem, t, seq, sent, values);
        if self.out.put(buf) {
            self.out.sent.fetch_add(1, Ordering::Relaxed);
        }
        // A network failure is counted and logged, never a reason to stop this host's graph.
        Ok(())
    }

    fn watermark(&mut self, t: Time) {
        if t == Time(u64::MAX) {
            if !self.ended && self.wanted() {
                self.mark(Kind::End, t);
            }
            self.ended = true;
        } else if self.out.sim.load(Ordering::Relaxed) && t > self.last_mark && self.wanted() {
            self.last_mark = t;
            self.mark(Kind::Watermark, t);
        }
    }
}
