//! Links between scheduler threads of one process, over a bounded crossbeam channel.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crossbeam_channel::{bounded, Receiver, RecvTimeoutError, SendTimeoutError, Sender};

use super::{Inbound, Outbound, TransportError};
use crate::runtime::LinkBuffer;
use crate::time::Time;

/// Widths up to this travel inline in the message, so sending never allocates.
const INLINE: usize = 16;
/// How often a blocked end re-checks the abort flag.
const POLL: Duration = Duration::from_millis(20);

enum Msg {
    Sample {
        t: Time,
        len: u8,
        inline: [f64; INLINE],
    },
    Wide {
        t: Time,
        values: Box<[f64]>,
    },
    Watermark(Time),
}

/// Producer end of an in-process cross-thread link.
pub struct ChannelOut {
    tx: Sender<Msg>,
    abort: std::sync::Arc<AtomicBool>,
}

/// Consumer end of an in-process cross-thread link.
pub struct ChannelIn {
    rx: Receiver<Msg>,
    /// Every sample stamped before this has been received.
    watermark: Time,
    closed: bool,
    /// A sample received ahead of the consumer's time in simulated time, kept until its tick comes so it
    /// does not push older samples out of the ring.
    ahead: Option<Msg>,
}

/// A bounded channel of `capacity` messages; `abort` unblocks a full sender when the run stops.
pub fn channel_pair(capacity: usize, abort: std::sync::Arc<AtomicBool>) -> (ChannelOut, ChannelIn) {
    let (tx, rx) = bounded(capacity);
    (
        ChannelOut { tx, abort },
        ChannelIn {
            rx,
            watermark: Time::ZERO,
            closed: false,
            ahead: None,
        },
    )
}

impl ChannelOut {
    fn put(&mut self, mut msg: Msg) -> Result<(), TransportError> {
        loop {
            match self.tx.send_timeout(msg, POLL) {
                Ok(()) => return Ok(()),
                Err(SendTimeoutError::Disconnected(_)) => return Err(TransportError::Disconnected),
                Err(SendTimeoutError::Timeout(m)) => {
                    if self.abort.load(Ordering::Relaxed) {
                        return Err(TransportError::Aborted);
                    }
                    msg = m;
                }
            }
        }
    }
}

impl Outbound for ChannelOut {
    fn send(&mut self, t: Time, values: &[f64]) -> Result<(), TransportError> {
        let msg = if values.len() <= INLINE {
            let mut inline = [0.0; INLINE];
            inline[..values.len()].copy_from_slice(values);
            Msg::Sample {
                t,
                len: values.len() as u8,
                inline,
            }
        } else {
            Msg::Wide {
                t,
                values: values.into(),
            }
        };
        self.put(msg)
    }

    fn watermark(&mut self, t: Time) {
        // A consumer that has gone is not an error here; the send path reports it.
        let _ = self.put(Msg::Watermark(t));
    }
}

impl ChannelIn {
    fn stamp(msg: &Msg) -> Option<Time> {
        match msg {
            Msg::Sample { t, .. } | Msg::Wide { t, .. } => Some(*t),
            Msg::Watermark(_) => None,
        }
    }

    /// Takes `msg` into `buf`, unless (in simulated time) it is stamped at or after `until`: then it is
    /// kept back for a later tick. Returns false when it was kept back.
    fn accept(&mut self, msg: Msg, buf: &mut LinkBuffer, until: Time, wait: bool) -> bool {
        if let Some(t) = Self::stamp(&msg) {
            self.watermark = self.watermark.max(t);
            if wait && t >= until {
                self.ahead = Some(msg);
                return false;
            }
            self.watermark = self.watermark.max(Time(t.0 + 1));
        }
        match msg {
            Msg::Sample { t, len, inline } => {
                buf.push(t, &inline[..len as usize]);
            }
            Msg::Wide { t, values } => {
                buf.push(t, &values);
            }
            Msg::Watermark(t) => self.watermark = self.watermark.max(t),
        }
        true
    }
}

impl Inbound for ChannelIn {
    fn sync(
        &mut self,
        buf: &mut LinkBuffer,
        until: Time,
        wait: bool,
        abort: &AtomicBool,
    ) -> Result<(), TransportError> {
        if let Some(msg) = self.ahead.take() {
            if !self.accept(msg, buf, until, wait) {
                return Ok(());
            }
        }
        while let Ok(msg) = self.rx.try_recv() {
            if !self.accept(msg, buf, until, wait) {
                return Ok(());
            }
        }
        while wait && !self.closed && self.watermark < until {
            match self.rx.recv_timeout(POLL) {
                Ok(msg) => {
                    if !self.accept(msg, buf, until, wait) {
                        return Ok(());
                    }
                }
                Err(RecvTimeoutError::Timeout) => {
                    if abort.load(Ordering::Relaxed) {
                        return Err(TransportError::Aborted);
                    }
                }
                // The producer finished: nothing more will come, proceed with what there is.
                Err(RecvTimeoutError::Disconnected) => self.closed = true,
            }
        }
        Ok(())
    }
}
