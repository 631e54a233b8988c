//! The checked numbers of the scene file: each refuses what it cannot hold (NaN, infinities,
//! magnitudes past 1e15) while it is parsed, so a message names the line and column of the bad
//! value; and the tuples vectors, colours and rotations are written as.

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

macro_rules! checked_f64 {
    ($(#[$doc:meta])* $name:ident, |$v:ident| $ok:expr, $expected:literal) => {
        checked_f64!($(#[$doc])* $name, |$v| $ok, $expected, crate::elements::flush_tiny);
    };
    ($(#[$doc:meta])* $name:ident, |$v:ident| $ok:expr, $expected:literal, $read:path) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(try_from = "f64", into = "f64")]
        pub struct $name(pub f64);

        impl TryFrom<f64> for $name {
            type Error = String;
            fn try_from($v: f64) -> Result<Self, String> {
                let original = $v;
                // The one rule for small numbers (`elements::MIN_MAGNITUDE`): below 1e-15 is 0.
                let $v = $read($v);
                if $ok {
                    Ok(Self($v))
                } else {
                    Err(format!(concat!("expected ", $expected, ", found {}"), number_text(original)))
                }
            }
        }

        impl From<$name> for f64 {
            fn from(value: $name) -> f64 {
                value.0
            }
        }
    };
}

pub use crate::elements::{MAX_MAGNITUDE, representable};

/// `v` as a message shows it: `200`, `0.5`, `1e39`, `NaN`.
pub(super) fn number_text(v: f64) -> String {
    if v.is_finite() && v != 0.0 && !(1e-6..1e16).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") }
}

checked_f64!(
    /// Any finite number of magnitude at most [`MAX_MAGNITUDE`].
    Finite, |v| representable(v), "a finite number, at most 1e15 in magnitude");
checked_f64!(
    /// Any finite number, however large: a quaternion's components, which are scaled to unit
    /// length on load and reach the GPU only then.
    AnyFinite, |v| v.is_finite(), "a finite number", std::convert::identity);
checked_f64!(
    /// A finite number >= 0, at most [`MAX_MAGNITUDE`].
    NonNegative, |v| representable(v) && v >= 0.0, "a finite number >= 0, at most 1e15");
checked_f64!(
    /// A finite number > 0, at most [`MAX_MAGNITUDE`].
    Positive, |v| representable(v) && v > 0.0, "a finite number of at least 1e-15, at most 1e15");
checked_f64!(
    /// A spot light's cutoff half-angle in degrees.
    CutoffDeg, |v| v > 0.0 && v <= 180.0, "a cutoff angle in degrees in [1e-15, 180]");
checked_f64!(
    /// A perspective camera's vertical field of view in degrees.
    FovDeg, |v| v > 0.0 && v < 180.0, "a vertical field of view in degrees, at least 1e-15 and below 180");

/// `(x, y, z)`.
pub type Vec3File = (Finite, Finite, Finite);
/// Linear `(r, g, b)`, each >= 0.
pub type ColorFile = (NonNegative, NonNegative, NonNegative);
/// Quaternion `(x, y, z, w)`, normalised on load.
pub type QuatFile = (AnyFinite, AnyFinite, AnyFinite, AnyFinite);

pub fn vec3_file(v: DVec3) -> Vec3File {
    (Finite(v.x), Finite(v.y), Finite(v.z))
}
pub(super) fn vec3_from(v: Vec3File) -> DVec3 {
    DVec3::new(v.0.0, v.1.0, v.2.0)
}
pub fn color_file(v: DVec3) -> ColorFile {
    (NonNegative(v.x), NonNegative(v.y), NonNegative(v.z))
}
pub fn quat_file(q: DQuat) -> QuatFile {
    (AnyFinite(q.x), AnyFinite(q.y), AnyFinite(q.z), AnyFinite(q.w))
}
pub(super) fn color_from(v: ColorFile) -> DVec3 {
    DVec3::new(v.0.0, v.1.0, v.2.0)
}
pub(super) fn is_default<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}
pub(super) fn white() -> ColorFile {
    color_file(DVec3::ONE)
}
pub(super) fn is_white(c: &ColorFile) -> bool {
    *c == white()
}
pub(super) fn yes() -> bool {
    true
}
#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
pub(super) fn is_true(b: &bool) -> bool {
    *b
}
