//! What mesh an entity draws, as stored in the scene file: a built-in primitive for now; the
//! importer adds model references.

use serde::{Deserialize, Serialize};

/// Segment count used when a primitive does not say.
pub const DEFAULT_SEGMENTS: u32 = 64;
/// Fewest segments a round primitive may have.
pub const MIN_SEGMENTS: u32 = 3;
/// Most segments a round primitive may have (a 1024-segment sphere has about 1M triangles).
pub const MAX_SEGMENTS: u32 = 1024;

fn default_segments() -> u32 {
    DEFAULT_SEGMENTS
}

#[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
fn is_default_segments(segments: &u32) -> bool {
    *segments == DEFAULT_SEGMENTS
}

/// Built-in shapes, each fitting the unit cube `[-0.5, 0.5]^3`; axial ones run along +Y.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// Unit square in the XZ plane facing +Y.
    Plane,
    /// Unit cube.
    Cube,
    /// UV sphere of radius 0.5 with `segments` around and `segments / 2` rings.
    Sphere {
        #[serde(default = "default_segments", skip_serializing_if = "is_default_segments")]
        segments: u32,
    },
    /// Cylinder of radius 0.5 and height 1 with flat caps.
    Cylinder {
        #[serde(default = "default_segments", skip_serializing_if = "is_default_segments")]
        segments: u32,
    },
    /// Cone of radius 0.5 and height 1, apex at +Y.
    Cone {
        #[serde(default = "default_segments", skip_serializing_if = "is_default_segments")]
        segments: u32,
    },
    /// Arrow along +Y from the origin to +1: a shaft and a head.
    Arrow {
        #[serde(default = "default_segments", skip_serializing_if = "is_default_segments")]
        segments: u32,
    },
}

impl Shape {
    /// Segment count of round shapes, `None` for plane and cube.
    pub fn segments(self) -> Option<u32> {
        match self {
            Self::Plane | Self::Cube => None,
            Self::Sphere { segments }
            | Self::Cylinder { segments }
            | Self::Cone { segments }
            | Self::Arrow { segments } => Some(segments),
        }
    }
}

/// Normals of a primitive: interpolated across faces, or one per face.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Shading {
    #[default]
    Smooth,
    Flat,
}

impl Shading {
    #[expect(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// The mesh an entity draws.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MeshRef {
    /// A built-in shape.
    Primitive {
        shape: Shape,
        #[serde(default, skip_serializing_if = "Shading::is_default")]
        shading: Shading,
    },
}
