//! The scene file, `*.lantern.ron`: RON text with a format version, stable entity ids, entities
//! in id order and default values left out, so a small edit is a small diff.
//!
//! Every number is checked while it is parsed, so an error names the line and column of the bad
//! value. `docs/scene-format.md` describes the format.
//!
//! `schema` is the serde form; `checks` what the parser cannot check; `to_world` and
//! `from_world` turn a file into a world and back; `from_model` is the scene of one model.

mod checks;
mod from_model;
mod from_world;
pub mod schema;
mod to_world;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use super::settings::{SceneSettings, ShadowSettings, ShadowTechnique};
pub use super::values::*;
pub use checks::{MAX_ENTITY_ID, unit_quaternion};
pub use from_model::scene_for_model;
pub use from_world::entity_file;
pub use schema::*;

/// The version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Why a scene file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    /// The file could not be read.
    #[error("{path}: cannot read the scene file: {source}")]
    Read { path: PathBuf, source: std::io::Error },
    /// The file could not be written; the previous file, if any, is intact.
    #[error("{path}: cannot save the scene file (the previous file is unchanged): {source}")]
    Write { path: PathBuf, source: std::io::Error },
    /// The file holds nothing but white space.
    #[error(
        "{origin}:1:1: the file is empty; expected a Lantern scene such as `(format_version: {FORMAT_VERSION}, entities: [])`"
    )]
    Empty { origin: String },
    /// RON syntax, an unknown field, a wrong type or an out-of-range value.
    #[error("{origin}:{line}:{col}: {message}")]
    Parse { origin: String, line: usize, col: usize, message: String },
    /// The file is well-formed but its entities do not fit together.
    #[error("{origin}{line}: entity {id}: {message}")]
    Entity { origin: String, line: String, id: u64, message: String },
    /// A version this build cannot read.
    #[error("{origin}: format_version {found} is not supported; this Lantern reads version {FORMAT_VERSION}")]
    Version { origin: String, found: u32 },
    /// Settings refer to something the file does not have.
    #[error("{origin}: settings: {message}")]
    Settings { origin: String, message: String },
}

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub format_version: u32,
    #[serde(default, skip_serializing_if = "is_default")]
    pub settings: SceneSettings,
    #[serde(default, deserialize_with = "bounded_entities")]
    pub entities: Vec<EntityFile>,
}

/// The most entities a scene file may hold, as a glTF file's nodes
/// (`import::gltf::MAX_MODEL_NODES`): the editor and the renderers hold each in memory (about
/// 2.5 KB an entity in the world and its file), so a scene past this is refused while it is
/// read, before it takes memory (docs/robustness.md).
pub const MAX_SCENE_ENTITIES: usize = 1_000_000;

/// The entity list, refused at the first entity past [`MAX_SCENE_ENTITIES`].
fn bounded_entities<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<Vec<EntityFile>, D::Error> {
    struct Bounded;
    impl<'de> serde::de::Visitor<'de> for Bounded {
        type Value = Vec<EntityFile>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            write!(f, "a list of at most {MAX_SCENE_ENTITIES} entities")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
            let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
            while let Some(entity) = seq.next_element()? {
                if out.len() == MAX_SCENE_ENTITIES {
                    return Err(serde::de::Error::custom(format!(
                        "more than {MAX_SCENE_ENTITIES} entities; a scene holds at most that many"
                    )));
                }
                out.push(entity);
            }
            Ok(out)
        }
    }
    deserializer.deserialize_seq(Bounded)
}

impl SceneFile {
    /// Parses and checks scene text; `origin` names it in messages (usually the path).
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Self, SceneFileError> {
        // A byte order mark some editors write at the start of UTF-8 files is not part of the text.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            return Err(SceneFileError::Empty { origin: origin.into() });
        }
        let file: Self = ron::Options::default().from_str(text).map_err(|e| SceneFileError::Parse {
            origin: origin.into(),
            line: e.span.start.line,
            col: e.span.start.col,
            message: e.code.to_string(),
        })?;
        file.check(text, origin)?;
        Ok(file)
    }

    /// Reads and checks a scene file.
    pub fn load(path: &Path) -> Result<Self, SceneFileError> {
        let text = crate::import::read_limited_as(path, crate::atomic_write::ReadAs::Scene)
            .and_then(|bytes| {
                String::from_utf8(bytes).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
            })
            .map_err(|source| SceneFileError::Read { path: path.into(), source })?;
        Self::from_ron_str(&text, &path.display().to_string())
    }

    /// The file's text: deterministic, so save, load, save gives identical bytes.
    pub fn to_ron_string(&self) -> String {
        let config = ron::ser::PrettyConfig::new().indentor("    ").struct_names(false);
        let mut text = ron::ser::to_string_pretty(self, config).expect("scene data always serialises");
        text.push('\n');
        text
    }

    /// Saves atomically: on failure the previous file is left as it was. It may replace the
    /// scene file it was read from, never a model or texture the run read (`atomic_write`).
    pub fn save(&self, path: &Path) -> Result<(), SceneFileError> {
        crate::atomic_write::write_scene_atomic(path, self.to_ron_string().as_bytes())
            .map_err(|source| SceneFileError::Write { path: path.into(), source })
    }
}
