//! Links between the hosts of a split graph over [zenoh](https://zenoh.io) (feature `zenoh`).
//!
//! Every output of a host's components is published on `myoflow/<graph>/<component>/<port>` in the
//! versioned little-endian format of [`wire`]; every input whose producer runs on another host
//! subscribes to its producer's key and feeds the samples, with the producer's time stamps, into the
//! consumer's link buffer, where the link's resampling policy reads them as it would in one process.
//! [`ZenohHost`] is a host's session, its presence on the network and the start it agrees on with
//! the other hosts; [`tools`] is what `myoflow echo` and `myoflow topics` use.

mod access;
mod config;
mod host;
mod peers;
mod publish;
mod report;
mod settings;
mod start;
mod subscribe;
pub mod tools;
pub mod wire;

pub use access::access_control;
pub use config::{host_config, tool_config, Endpoints, EMBEDDED_DEFAULTS};
pub use host::{HostOptions, ZenohHost};
pub use publish::{unix_now_ns, TopicOut, ZenohOutbound};
pub use settings::{check_hosts, HostMode, HostSettings};
pub use start::START_MARGIN;
pub use subscribe::{declare_inbound, LinkStats, ZenohInbound};
/// The zenoh crate this transport is built on, for tools and tests that talk to it directly.
pub use zenoh as zenoh_crate;
