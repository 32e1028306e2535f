//! Errors of the mesh loaders (OBJ, MTL, PLY, glTF): each names the file and where in it.

use std::fmt;
use std::path::PathBuf;

/// Where in a mesh file a problem is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MeshPlace {
    /// A text format: 1-based line (and column, 0 when unknown).
    Line {
        /// 1-based line.
        line: u32,
        /// 1-based column, or 0 when only the line is known.
        column: u32,
    },
    /// A binary format: byte offset from the start of the file.
    Byte(u64),
    /// The file as a whole.
    File,
}

/// A mesh file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file (or a file it refers to) cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The path that was tried.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A record of the file is wrong.
    #[error("{}{place}: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Where in it.
        place: MeshPlace,
        /// What is wrong, and what would be accepted.
        message: String,
    },
    /// The file holds no triangles.
    #[error("{}: the mesh has no triangles", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The file's extension is not one phong reads.
    #[error("{}: unknown mesh format \"{extension}\"; use .obj, .ply, .gltf or .glb", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// Its extension.
        extension: String,
    },
}

impl fmt::Display for MeshPlace {
    /// `:12:5`, `:12`, ` (byte 1234)` or nothing, to follow a file name.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshPlace::Line { line, column: 0 } => write!(f, ":{line}"),
            MeshPlace::Line { line, column } => write!(f, ":{line}:{column}"),
            MeshPlace::Byte(offset) => write!(f, " (byte {offset})"),
            MeshPlace::File => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_malformed_record_prints_file_line_and_column() {
        let error = MeshError::Malformed {
            path: "bad.obj".into(),
            place: MeshPlace::Line { line: 3, column: 7 },
            message: "face index 9 is out of range; the file has 4 vertices".into(),
        };
        assert_eq!(
            error.to_string(),
            "bad.obj:3:7: face index 9 is out of range; the file has 4 vertices"
        );
        let binary = MeshError::Malformed {
            path: "bad.ply".into(),
            place: MeshPlace::Byte(120),
            message: "the file ends inside vertex 4".into(),
        };
        assert_eq!(
            binary.to_string(),
            "bad.ply (byte 120): the file ends inside vertex 4"
        );
    }
}
