//! `mat_file_converter`: converts a folder of `.mat` files to `.obj` / `.tiff`.
//!
//! Every `.mat` (case-insensitive extension) in the folder (not recursive),
//! in natural name order:
//! - holding a mesh (see [`crate::mat`]) → `<stem>.obj` in `out_dir`;
//! - else holding a 2-D/3-D numeric array → multi-page `<stem>.tiff`, one
//!   page per z slice (MATLAB `A(:,:,k)`), image row = MATLAB's first index,
//!   column = second (see [`crate::mat::ImageStack`]). Sample types: uint8 and
//!   logical → 8-bit, uint16 → 16-bit, single → 32-bit float; double and other
//!   integer classes → 32-bit float. Uncompressed, grayscale.
//!
//! A file that fails is recorded in [`ConvertSummary::failed`] with the reason;
//! the others still convert.

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use tiff::encoder::{TiffEncoder, colortype};

use crate::mat::{ImageData, ImageStack, MatContent, read_mat_content};

/// What one converted file became.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConvertedKind {
    /// A mesh written as OBJ.
    Mesh {
        /// Vertex count.
        n_vertices: usize,
        /// Face count.
        n_faces: usize,
    },
    /// An image stack written as TIFF.
    Image {
        /// Width (columns).
        width: usize,
        /// Height (rows).
        height: usize,
        /// Page count.
        pages: usize,
    },
}

/// One successful conversion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Converted {
    /// The `.mat` file.
    pub source: PathBuf,
    /// The file written.
    pub output: PathBuf,
    /// What it held.
    pub kind: ConvertedKind,
}

/// One failed conversion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failed {
    /// The `.mat` file.
    pub source: PathBuf,
    /// Why (a full error message naming the file).
    pub reason: String,
}

/// Result of [`convert_mat_folder`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ConvertSummary {
    /// Files converted, in natural name order.
    pub converted: Vec<Converted>,
    /// Files that could not be converted, with reasons.
    pub failed: Vec<Failed>,
}

/// Errors that stop the whole conversion (per-file errors do not).
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    /// The input folder cannot be listed.
    #[error("{}: cannot list folder: {source}", path.display())]
    ReadDir {
        /// The folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The output folder cannot be created.
    #[error("{}: cannot create output folder: {source}", path.display())]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

/// Converts every `.mat` in `folder` into `out_dir` (created if missing).
pub fn convert_mat_folder(folder: &Path, out_dir: &Path) -> Result<ConvertSummary, ConvertError> {
    let entries = std::fs::read_dir(folder).map_err(|source| ConvertError::ReadDir { path: folder.to_path_buf(), source })?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("mat")))
        .collect();
    files.sort_by(|a, b| {
        let an = a.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let bn = b.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        crate::natural_cmp(&an, &bn)
    });
    std::fs::create_dir_all(out_dir).map_err(|source| ConvertError::CreateDir { path: out_dir.to_path_buf(), source })?;
    let mut summary = ConvertSummary::default();
    for src in files {
        match convert_one(&src, out_dir) {
            Ok(c) => summary.converted.push(c),
            Err(reason) => summary.failed.push(Failed { source: src, reason }),
        }
    }
    Ok(summary)
}

fn convert_one(src: &Path, out_dir: &Path) -> Result<Converted, String> {
    let stem = src.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    match read_mat_content(src).map_err(|e| e.to_string())? {
        MatContent::Mesh(mesh) => {
            let output = out_dir.join(format!("{stem}.obj"));
            crate::write_obj(&output, &mesh).map_err(|e| e.to_string())?;
            Ok(Converted {
                source: src.to_path_buf(),
                output,
                kind: ConvertedKind::Mesh { n_vertices: mesh.n_vertices(), n_faces: mesh.n_faces() },
            })
        }
        MatContent::Image(img) => {
            let output = out_dir.join(format!("{stem}.tiff"));
            write_tiff(&output, &img)?;
            Ok(Converted {
                source: src.to_path_buf(),
                output,
                kind: ConvertedKind::Image { width: img.cols, height: img.rows, pages: img.pages },
            })
        }
    }
}

/// Writes an image stack as an uncompressed multi-page grayscale TIFF.
pub fn write_tiff(output: &Path, img: &ImageStack) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("{}: cannot write TIFF: {e}", output.display());
    let (w, h) = match (u32::try_from(img.cols), u32::try_from(img.rows)) {
        (Ok(w), Ok(h)) if w > 0 && h > 0 => (w, h),
        _ => return Err(format!("{}: invalid image size {}×{}", output.display(), img.rows, img.cols)),
    };
    let file = File::create(output).map_err(|e| err(&e))?;
    let mut enc = TiffEncoder::new(BufWriter::new(file)).map_err(|e| err(&e))?;
    let page = img.rows * img.cols;
    match &img.data {
        ImageData::U8(d) => pages::<_, colortype::Gray8>(&mut enc, w, h, d, page),
        ImageData::U16(d) => pages::<_, colortype::Gray16>(&mut enc, w, h, d, page),
        ImageData::F32(d) => pages::<_, colortype::Gray32Float>(&mut enc, w, h, d, page),
    }
    .map_err(|e| err(&e))
}

fn pages<W: Write + Seek, C: colortype::ColorType>(
    enc: &mut TiffEncoder<W>,
    w: u32,
    h: u32,
    data: &[C::Inner],
    page: usize,
) -> Result<(), tiff::TiffError>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    for chunk in data.chunks(page.max(1)) {
        enc.write_image::<C>(w, h, chunk)?;
    }
    Ok(())
}
