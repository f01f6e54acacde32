//! A copy of every sample an output publishes, kept in memory (for tests and tools; it allocates).

use std::sync::{Arc, Mutex};

use super::{Outbound, TransportError};
use crate::time::Time;

/// Recorded samples: time stamp and channels.
type Samples = Arc<Mutex<Vec<(Time, Vec<f64>)>>>;

/// The samples recorded from one output, shared with the runtime that fills it.
#[derive(Clone, Debug, Default)]
pub struct Tap {
    samples: Samples,
}

impl Tap {
    pub fn new() -> Tap {
        Tap::default()
    }
    /// Everything recorded so far.
    pub fn samples(&self) -> Vec<(Time, Vec<f64>)> {
        self.samples.lock().map(|s| s.clone()).unwrap_or_default()
    }
    /// Channel `ch` of every sample.
    pub fn channel(&self, ch: usize) -> Vec<f64> {
        self.samples().iter().map(|(_, v)| v[ch]).collect()
    }
    pub fn outbound(&self) -> TapOut {
        TapOut {
            samples: self.samples.clone(),
        }
    }
}

pub struct TapOut {
    samples: Samples,
}

impl Outbound for TapOut {
    fn send(&mut self, t: Time, values: &[f64]) -> Result<(), TransportError> {
        if let Ok(mut s) = self.samples.lock() {
            s.push((t, values.to_vec()));
        }
        Ok(())
    }
}
