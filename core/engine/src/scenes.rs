//! Scene discovery: a root folder holds one folder per scene; a scene's
//! frames are its mesh files in natural order (`model_2` before `model_10`).
//!
//! A root folder that holds mesh files itself and no scene folders is taken
//! as one scene named after the folder, so a single sequence needs no extra
//! nesting.

use std::path::{Path, PathBuf};

use dynmesh_meshio::{is_mesh_file, natural_cmp};

/// One time sequence of meshes.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The scene folder's name (`scene1`); results go to `<out>/<name>/`.
    pub name: String,
    /// The scene folder.
    pub dir: PathBuf,
    /// The frames, in natural order of their file names.
    pub frames: Vec<PathBuf>,
}

impl Scene {
    /// The file name of frame `i` (the `frame` column of the tables).
    pub fn frame_name(&self, i: usize) -> String {
        self.frames
            .get(i)
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

/// Why scenes could not be listed.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot list the folder: {reason}")]
    Unreadable { path: PathBuf, reason: String },
    #[error("{path}: no scenes found (expected one folder per scene holding mesh files: .obj, .off, .ply, .stl, .vtp, .mat)")]
    NoScenes { path: PathBuf },
}

/// The mesh files of a folder, in natural order (not recursive).
pub fn frames_in(dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let mut frames = Vec::new();
    for entry in read_dir(dir)? {
        if entry.is_file() && is_mesh_file(&entry) {
            frames.push(entry);
        }
    }
    sort_naturally(&mut frames);
    Ok(frames)
}

/// The scenes under `root`, in natural order of their names. Folders without
/// mesh files are not scenes (e.g. a `Results` folder).
pub fn discover(root: &Path) -> Result<Vec<Scene>, SceneError> {
    let mut dirs: Vec<PathBuf> = read_dir(root)?.into_iter().filter(|p| p.is_dir()).collect();
    sort_naturally(&mut dirs);
    let mut scenes = Vec::new();
    for dir in dirs {
        let frames = frames_in(&dir)?;
        if frames.is_empty() {
            continue;
        }
        scenes.push(Scene { name: file_name(&dir), dir, frames });
    }
    if scenes.is_empty() {
        let frames = frames_in(root)?;
        if !frames.is_empty() {
            scenes.push(Scene { name: file_name(root), dir: root.to_path_buf(), frames });
        }
    }
    if scenes.is_empty() {
        return Err(SceneError::NoScenes { path: root.to_path_buf() });
    }
    Ok(scenes)
}

fn read_dir(dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let unreadable = |e: std::io::Error| SceneError::Unreadable { path: dir.to_path_buf(), reason: e.to_string() };
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(unreadable)? {
        out.push(entry.map_err(unreadable)?.path());
    }
    Ok(out)
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| p.display().to_string())
}

fn sort_naturally(paths: &mut [PathBuf]) {
    paths.sort_by(|a, b| natural_cmp(&file_name(a), &file_name(b)));
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn touch(p: &Path) {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, b"").unwrap();
    }

    #[test]
    fn scenes_and_frames_in_natural_order() {
        let d = tempfile::tempdir().unwrap();
        for f in ["scene10/model_0.obj", "scene2/model_10.obj", "scene2/model_2.obj", "scene2/model_1.PLY", "scene2/notes.txt"] {
            touch(&d.path().join(f));
        }
        std::fs::create_dir_all(d.path().join("empty")).unwrap();
        let s = discover(d.path()).unwrap();
        let names: Vec<&str> = s.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["scene2", "scene10"]);
        let frames: Vec<String> = (0..s[0].frames.len()).map(|i| s[0].frame_name(i)).collect();
        assert_eq!(frames, ["model_1.PLY", "model_2.obj", "model_10.obj"]);
    }

    #[test]
    fn a_folder_of_frames_is_one_scene_and_an_empty_root_is_an_error() {
        let d = tempfile::tempdir().unwrap();
        assert!(matches!(discover(d.path()), Err(SceneError::NoScenes { .. })));
        touch(&d.path().join("seq/a_1.obj"));
        let s = discover(&d.path().join("seq")).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].name, "seq");
        assert!(matches!(discover(&d.path().join("missing")), Err(SceneError::Unreadable { .. })));
    }
}
