//! What flows on a link, shared by every stage below the graph: the consumer-side ring of samples
//! ([`LinkBuffer`]), the resampling policies ([`Resample`]) with their arithmetic, and the per-port state
//! a component's context reads and writes.

mod buffer;
mod policy;
pub(crate) mod reader;
pub(crate) mod state;

pub use buffer::LinkBuffer;
pub use policy::Resample;
pub(crate) use reader::Reader;
pub(crate) use state::{DirectTarget, InputState, OutputState};

/// Copies one sample's channels; a single channel without a call to `memcpy` (most ports are one or
/// a few channels wide, and a sample is copied at every push and every read).
#[inline]
pub(crate) fn copy_values(dst: &mut [f64], src: &[f64]) {
    match (dst, src) {
        ([d], [s]) => *d = *s,
        (dst, src) => dst.copy_from_slice(src),
    }
}
