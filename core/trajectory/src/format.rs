//! The file formats a frame can be saved in.

use std::fmt;
use std::str::FromStr;

use crate::TrajectoryError;

/// A frame file format. OBJ, PLY and STL hold the geometry only (point fields
/// go to a `frame_XXXX_fields.npz` side-car); VTP holds the fields too.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FrameFormat {
    /// Wavefront OBJ text, coordinates with shortest round-trip precision.
    Obj,
    /// Binary little-endian PLY, `double` coordinates.
    Ply,
    /// Binary STL: coordinates rounded to `f32`, no shared vertex numbering
    /// (the side-car records how to map the fields, see [`crate::write_frame`]).
    Stl,
    /// VTK XML PolyData, ASCII, with the fields as `<PointData>` arrays.
    Vtp,
}

impl FrameFormat {
    /// Every format, in the order [`crate::load_trajectory`] prefers when no
    /// format is given: VTP (it carries the fields), OBJ, PLY, STL.
    pub const LOAD_PREFERENCE: [FrameFormat; 4] = [FrameFormat::Vtp, FrameFormat::Obj, FrameFormat::Ply, FrameFormat::Stl];

    /// The file extension, lower case, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            FrameFormat::Obj => "obj",
            FrameFormat::Ply => "ply",
            FrameFormat::Stl => "stl",
            FrameFormat::Vtp => "vtp",
        }
    }

    /// True for the formats that cannot hold point fields (OBJ, PLY, STL).
    pub fn is_geometry_only(self) -> bool {
        self != FrameFormat::Vtp
    }

    /// Parses a list of names (e.g. the `save_formats` tuple), keeping the
    /// first occurrence of each format.
    pub fn parse_list<I, S>(names: I) -> Result<Vec<FrameFormat>, TrajectoryError>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        let mut out = Vec::new();
        for name in names {
            let f: FrameFormat = name.as_ref().parse()?;
            if !out.contains(&f) {
                out.push(f);
            }
        }
        Ok(out)
    }
}

impl fmt::Display for FrameFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.extension())
    }
}

impl FromStr for FrameFormat {
    type Err = TrajectoryError;

    /// `obj`, `ply`, `stl` or `vtp`, case-insensitive, surrounding spaces
    /// ignored; the error lists the valid names.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "obj" => Ok(FrameFormat::Obj),
            "ply" => Ok(FrameFormat::Ply),
            "stl" => Ok(FrameFormat::Stl),
            "vtp" => Ok(FrameFormat::Vtp),
            _ => Err(TrajectoryError::UnknownFormat { name: s.to_string() }),
        }
    }
}
