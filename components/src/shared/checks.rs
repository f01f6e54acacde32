//! Param checks several kinds share: a number within bounds (NaN refused), the wearer's stature,
//! body mass and segment lengths as `driver.exo_sim` bounds them, and a sink's output directory.

use std::path::Path;

use myoflow_engine::{BuildError, DeclareContext};

use crate::shared::kinematics::exo7::SegmentLengths;

/// Refuses a value outside [lo, hi] (NaN included), at `name`.
pub fn within(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), BuildError> {
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(BuildError::param(
            name,
            format!("must be from {lo} to {hi}, not {v:?}"),
        ))
    }
}

/// Checks the wearer's stature, mass and lengths as `driver.exo_sim` does, and returns the lengths.
pub fn wearer_lengths(
    stature_m: f64,
    body_mass_kg: f64,
    segment_lengths_m: Option<[f64; 3]>,
) -> Result<SegmentLengths, BuildError> {
    within("stature_m", stature_m, 0.5, 2.5)?;
    within("body_mass_kg", body_mass_kg, 10.0, 300.0)?;
    match segment_lengths_m {
        Some(l) => {
            for (i, v) in l.iter().enumerate() {
                within(&format!("segment_lengths_m[{i}]"), *v, 0.01, 1.0)?;
            }
            Ok(SegmentLengths {
                upper_arm_m: l[0],
                forearm_m: l[1],
                hand_m: l[2],
            })
        }
        None => Ok(SegmentLengths::de_leva(stature_m)),
    }
}

/// Refuses, at `dir`, an output directory outside where a graph may write or that is an existing
/// file, and any of `files` in it that may not be written.
pub fn output_dir(cx: &DeclareContext<'_>, dir: &Path, files: &[&str]) -> Result<(), BuildError> {
    let resolved = cx.resolve_output("dir", dir)?;
    if resolved.exists() && !resolved.is_dir() {
        return Err(BuildError::param(
            "dir",
            format!("`{}` is a file; name a directory", resolved.display()),
        ));
    }
    for name in files {
        cx.resolve_output("dir", &dir.join(name))?;
    }
    Ok(())
}
