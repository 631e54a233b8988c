//! Atomic file writes: a temporary file beside the target, flushed, then renamed over it, so a
//! save that fails halfway leaves the previous file intact. A symbolic link is written through
//! to its target (the link stays), and the target keeps its permissions, as editors do.
//!
//! Every write also passes one gate: the target (after its links) must be a regular file or not
//! exist (never a device, a FIFO or a folder, which a rename would turn into a regular file), and
//! must not be a file this run has read (a scene, a model, a texture, a buffer: the readers note
//! each file with [`note_read`]), through links and hard links. A scene may be saved over the
//! scene file it was read from ([`write_scene_atomic`]), never over a model or texture.

use std::collections::HashMap;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What a file read by this run was read as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ReadAs {
    /// A scene file: saving the scene over it is what Save does.
    Scene,
    /// A model, texture, material library or buffer: never replaced by Lantern.
    Asset,
}

/// The files this process has read: by (device, inode) where the platform has them, else by
/// canonical path, each with the path it was read by and what it was read as.
static READ: Mutex<Option<ReadFiles>> = Mutex::new(None);

type ReadFiles = HashMap<FileKey, Vec<(PathBuf, ReadAs)>>;

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum FileKey {
    #[cfg(unix)]
    Inode(u64, u64),
    #[cfg(not(unix))]
    Path(PathBuf),
}

fn file_key(path: &Path) -> Option<FileKey> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        let meta = fs::metadata(path).ok()?;
        Some(FileKey::Inode(meta.dev(), meta.ino()))
    }
    #[cfg(not(unix))]
    {
        fs::canonicalize(path).ok().map(FileKey::Path)
    }
}

/// Notes that this run read `path` (as `what`): no write of this process will replace it.
pub fn note_read(path: &Path, what: ReadAs) {
    if let (Some(key), Ok(mut read)) = (file_key(path), READ.lock()) {
        let entry = read.get_or_insert_with(HashMap::new).entry(key).or_default();
        if !entry.iter().any(|(p, w)| p == path && *w == what) {
            entry.push((path.to_path_buf(), what));
        }
    }
}

/// Why writing to `target` (links already followed) is refused, if it is: not a regular file,
/// or a file this run read (a scene file too unless `scene_may_be_replaced`).
fn refusal(target: &Path, scene_may_be_replaced: bool) -> Option<String> {
    let meta = fs::metadata(target).ok()?;
    if !meta.is_file() {
        return Some("exists and is not a regular file (a folder, device or pipe); choose another file".into());
    }
    let key = file_key(target)?;
    let read = READ.lock().ok()?;
    let reads = read.as_ref()?.get(&key)?;
    // Still the file that was read: its path leads to the same inode (a file deleted since,
    // whose inode a new file took, is not it).
    let is = |what| reads.iter().any(|(path, w)| *w == what && file_key(path).as_ref() == Some(&key));
    if is(ReadAs::Asset) || (!scene_may_be_replaced && is(ReadAs::Scene)) {
        return Some(
            "is a file this run reads (the scene, a model, a texture or a buffer), through a link or not; \
             choose another file"
                .into(),
        );
    }
    None
}

/// Whether [`write_atomic`] would refuse `path`, and why (commands check every output before
/// writing any).
pub fn check_output(path: &Path) -> Result<(), String> {
    let target = link_target(path).map_err(|e| format!("{}: {e}", path.display()))?;
    match refusal(&target, false) {
        Some(why) => Err(format!("{}: {why}", path.display())),
        None => Ok(()),
    }
}

/// Writes `bytes` to `path` atomically: readers see the old file or the new one, never a mix.
/// Refused (an error of kind `PermissionDenied`) where the gate above refuses.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, &mut |file| file.write_all(bytes))
}

/// [`write_atomic`] for a scene file: it may replace the scene file it was read from (Save),
/// but nothing else the run read.
pub fn write_scene_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_gated(path, true, &mut |file| file.write_all(bytes))?;
    // The saved file is the scene's now (a new inode): protected as the one read was.
    note_read(&link_target(path)?, ReadAs::Scene);
    Ok(())
}

/// [`write_atomic`] of what `write` writes, through a buffer, for files too large to hold in
/// memory first. An error from `write` (or a cancel it reports as one) leaves the previous file.
pub fn write_atomic_with(path: &Path, write: &mut dyn FnMut(&mut dyn io::Write) -> io::Result<()>) -> io::Result<()> {
    write_gated(path, false, write)
}

fn write_gated(
    path: &Path,
    scene_may_be_replaced: bool,
    write: &mut dyn FnMut(&mut dyn io::Write) -> io::Result<()>,
) -> io::Result<()> {
    let target = link_target(path)?;
    let path = target.as_path();
    if let Some(why) = refusal(path, scene_may_be_replaced) {
        return Err(io::Error::new(io::ErrorKind::PermissionDenied, why));
    }
    let permissions = fs::metadata(path).ok().map(|m| m.permissions());
    let temp = temp_path_for(path);
    let result = (|| {
        let file = fs::File::create(&temp)?;
        if let Some(permissions) = permissions {
            file.set_permissions(permissions)?;
        }
        let mut buffered = io::BufWriter::with_capacity(1 << 20, file);
        write(&mut buffered)?;
        let file = buffered.into_inner().map_err(io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&temp, path)?;
        // Make the rename itself durable; not every platform can open a directory.
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
            && let Ok(dir) = fs::File::open(dir)
        {
            dir.sync_all().ok();
        }
        Ok(())
    })();
    if result.is_err() {
        fs::remove_file(&temp).ok();
    }
    result
}

/// Where a write to `path` goes: `path` itself, or the file its chain of symbolic links ends at
/// (which need not exist yet). A chain longer than 40 links is an error, as for the OS.
fn link_target(path: &Path) -> io::Result<PathBuf> {
    let mut at = path.to_path_buf();
    for _ in 0..40 {
        match fs::symlink_metadata(&at) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let next = fs::read_link(&at)?;
                at = match at.parent() {
                    Some(parent) if next.is_relative() => parent.join(next),
                    _ => next,
                };
            }
            _ => return Ok(at),
        }
    }
    Err(io::Error::other(format!("{}: too many levels of symbolic links", path.display())))
}

/// `dir/.name.tmp-PID`: hidden, in the same folder (so the rename cannot cross file systems).
fn temp_path_for(path: &Path) -> PathBuf {
    let name = path.file_name().map_or_else(|| "lantern".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_and_leaves_no_temporary_behind() {
        let dir = std::env::temp_dir().join(format!("lantern-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scene.lantern.ron");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "{names:?}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn writes_through_a_link_and_keeps_the_permissions() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = std::env::temp_dir().join(format!("lantern-atomic-link-{}", std::process::id()));
        fs::create_dir_all(dir.join("real")).unwrap();
        let target = dir.join("real/scene.lantern.ron");
        fs::write(&target, b"old").unwrap();
        fs::set_permissions(&target, fs::Permissions::from_mode(0o600)).unwrap();
        let link = dir.join("link.lantern.ron");
        std::os::unix::fs::symlink("real/scene.lantern.ron", &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(fs::read(&target).unwrap(), b"new");
        assert_eq!(fs::metadata(&target).unwrap().permissions().mode() & 0o777, 0o600);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn files_read_are_never_written_and_scenes_only_by_a_scene_save() {
        let dir = std::env::temp_dir().join(format!("lantern-atomic-read-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let (model, scene) = (dir.join("model.obj"), dir.join("scene.lantern.ron"));
        fs::write(&model, b"v 0 0 0").unwrap();
        fs::write(&scene, b"scene").unwrap();
        note_read(&model, ReadAs::Asset);
        note_read(&scene, ReadAs::Scene);
        let hard = dir.join("hard.png");
        fs::hard_link(&model, &hard).unwrap();
        for target in [&model, &hard] {
            let error = write_atomic(target, b"image").unwrap_err();
            assert_eq!(error.kind(), io::ErrorKind::PermissionDenied, "{error}");
            assert!(write_scene_atomic(target, b"scene").is_err(), "a model is never a scene's target");
        }
        assert!(write_atomic(&scene, b"image").is_err(), "a render is not written over the scene");
        write_scene_atomic(&scene, b"saved").unwrap();
        assert_eq!(fs::read(&model).unwrap(), b"v 0 0 0");
        assert_eq!(fs::read(&scene).unwrap(), b"saved");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_read_then_deleted_leaves_its_inode_free() {
        let dir = std::env::temp_dir().join(format!("lantern-atomic-deleted-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let texture = dir.join("texture.png");
        fs::write(&texture, b"png").unwrap();
        note_read(&texture, ReadAs::Asset);
        fs::remove_file(&texture).unwrap();
        // New files, the file system free to give one the inode the texture had: not it.
        for i in 0..8 {
            let other = dir.join(format!("render-{i}.png"));
            write_atomic(&other, b"new").unwrap();
            write_atomic(&other, b"newer").unwrap();
            assert_eq!(fs::read(&other).unwrap(), b"newer");
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_link_to_a_device_stays_a_link_and_the_device_is_not_written() {
        let dir = std::env::temp_dir().join(format!("lantern-atomic-device-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let link = dir.join("out.png");
        std::os::unix::fs::symlink("/dev/null", &link).unwrap();
        assert!(write_atomic(&link, b"image").is_err());
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "still a link");
        assert!(check_output(&dir).is_err(), "a folder");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_keeps_the_previous_file() {
        let dir = std::env::temp_dir().join(format!("lantern-atomic-fail-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("scene.lantern.ron");
        write_atomic(&path, b"previous").unwrap();
        // A directory where the temporary file should go makes the write fail before the rename.
        fs::create_dir_all(temp_path_for(&path)).unwrap();
        assert!(write_atomic(&path, b"new").is_err());
        assert_eq!(fs::read(&path).unwrap(), b"previous");
        fs::remove_dir_all(&dir).unwrap();
    }
}
