//! What several kinds share, in one place: maths that knows nothing of the engine ([`dsp`],
//! [`dynamics`], [`kinematics`], [`sysid`], the exoskeleton's [`muscle_model`] and its
//! [`neurofuzzy`] modifier), the moving-window feeding of the windowed filters
//! ([`dsp::moving_window`]), the scoring sinks' trial tables ([`report`]), the TOML model files'
//! common checks ([`model_file`]), param checks ([`checks`]), crash-safe file writing
//! ([`files`]), the figures' common layout, captions and CSV data ([`figure`]) and MCAP recordings of ports ([`recording`]).

pub mod bayes;
pub mod checks;
pub mod clik;
pub mod dsp;
pub mod dynamics;
pub mod figure;
pub mod files;
pub mod kinematics;
pub mod model_file;
pub mod muscle_model;
pub mod neurofuzzy;
pub mod recording;
pub mod report;
pub mod sysid;

#[cfg(test)]
pub(crate) mod scratch;
