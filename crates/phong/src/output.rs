//! Writing images to files, atomically: the bytes go to a temporary file beside the target,
//! which is renamed over the target only when everything was written. A failed or interrupted
//! write never leaves a half-written image, and an existing file is replaced only on success.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::image::{EncodeError, Framebuffer};

/// The image formats, chosen by the output file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// `.png`: 8-bit RGB in the scene's encoding.
    Png,
    /// `.pfm`: 32-bit float linear RGB, unclamped.
    Pfm,
    /// `.exr`: 32-bit float linear RGB, unclamped.
    Exr,
}

/// Why an image could not be saved.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The extension names no format we write.
    #[error("{path}: unknown image format \"{extension}\"; use .png, .pfm or .exr")]
    UnknownFormat {
        /// The output path.
        path: PathBuf,
        /// Its extension (empty when it has none).
        extension: String,
    },
    /// The folder of the output does not exist or is not a folder.
    #[error("{path}: the folder {folder} does not exist")]
    MissingFolder {
        /// The output path.
        path: PathBuf,
        /// The folder that should hold it.
        folder: PathBuf,
    },
    /// Creating, writing or renaming failed.
    #[error("{path}: {source}")]
    Io {
        /// The output path.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// Encoding failed.
    #[error("{path}: {source}")]
    Encode {
        /// The output path.
        path: PathBuf,
        /// What the encoder said.
        source: EncodeError,
    },
}

impl ImageFormat {
    /// The format named by the path's extension (case-insensitive).
    ///
    /// # Errors
    /// [`OutputError::UnknownFormat`] for any other extension.
    pub fn from_path(path: &Path) -> Result<Self, OutputError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match extension.as_str() {
            "png" => Ok(Self::Png),
            "pfm" => Ok(Self::Pfm),
            "exr" => Ok(Self::Exr),
            _ => Err(OutputError::UnknownFormat {
                path: path.to_owned(),
                extension,
            }),
        }
    }
}

/// Checks, before rendering, that an image can be written at `path`: a known extension and
/// an existing folder. Returns the format.
///
/// # Errors
/// [`OutputError::UnknownFormat`] or [`OutputError::MissingFolder`].
pub fn check_output_path(path: &Path) -> Result<ImageFormat, OutputError> {
    let format = ImageFormat::from_path(path)?;
    let folder = folder_of(path);
    if !folder.is_dir() {
        return Err(OutputError::MissingFolder {
            path: path.to_owned(),
            folder,
        });
    }
    Ok(format)
}

/// Saves the image at `path` in the format its extension names, atomically.
///
/// # Errors
/// When the extension is unknown, or creating, encoding, writing or renaming fails; the
/// target is then untouched and no temporary file is left.
pub fn save(image: &Framebuffer, path: &Path) -> Result<(), OutputError> {
    let format = ImageFormat::from_path(path)?;
    write_atomically(path, |out| match format {
        ImageFormat::Png => image.write_png(out),
        ImageFormat::Pfm => image.write_pfm(out),
        ImageFormat::Exr => image.write_exr(out),
    })
}

/// Writes a file through `write`, atomically: into a temporary file beside `path`, then
/// renamed to `path`. On any error the temporary file is removed and `path` is untouched.
///
/// # Errors
/// When `write` fails, or creating, flushing or renaming the file fails.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&File>) -> Result<(), EncodeError>,
) -> Result<(), OutputError> {
    let io_error = |source| OutputError::Io {
        path: path.to_owned(),
        source,
    };
    let (temporary, file) = create_temporary_beside(path).map_err(io_error)?;
    let written = (|| {
        let mut out = BufWriter::new(&file);
        write(&mut out).map_err(|source| OutputError::Encode {
            path: path.to_owned(),
            source,
        })?;
        out.flush().map_err(io_error)?;
        drop(out);
        file.sync_all().map_err(io_error)?;
        fs::rename(&temporary, path).map_err(io_error)
    })();
    if written.is_err() {
        let _ = fs::remove_file(&temporary);
    }
    written
}

/// Makes the names of this process's temporary files unique (with `create_new`, two
/// processes writing beside the same target never share one either).
static TEMPORARY_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The name of a temporary file beside `path`: `.NAME.phong-N.tmp`.
fn temporary_name(path: &Path, n: u64) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    folder_of(path).join(format!(".{name}.phong-{n}.tmp"))
}

fn create_temporary_beside(path: &Path) -> io::Result<(PathBuf, File)> {
    loop {
        let n = TEMPORARY_COUNTER.fetch_add(1, Ordering::Relaxed);
        let candidate = temporary_name(path, n);
        match OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&candidate)
        {
            Ok(file) => return Ok((candidate, file)),
            Err(error) if error.kind() == io::ErrorKind::AlreadyExists && n < 1_000_000 => {}
            Err(error) => return Err(error),
        }
    }
}

/// The folder that holds `path` (`.` for a bare file name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.to_owned(),
        _ => PathBuf::from("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_format_follows_the_extension() {
        assert_eq!(
            ImageFormat::from_path(Path::new("a/b.PNG")).unwrap(),
            ImageFormat::Png
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("b.pfm")).unwrap(),
            ImageFormat::Pfm
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("b.exr")).unwrap(),
            ImageFormat::Exr
        );
        assert!(ImageFormat::from_path(Path::new("b.jpg")).is_err());
    }

    #[test]
    fn saving_replaces_the_file_and_leaves_no_temporary() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("out.png");
        fs::write(&path, b"old").unwrap();
        save(&Framebuffer::new(2, 2), &path).unwrap();
        assert_eq!(&fs::read(&path).unwrap()[1..4], b"PNG");
        let names: Vec<_> = fs::read_dir(folder.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let folder = tempfile::tempdir().unwrap();
        let path = folder.path().join("out.png");
        fs::write(&path, b"old").unwrap();
        let result = write_atomically(&path, |_| {
            Err(EncodeError::Io(io::Error::other("disk full")))
        });
        assert!(result.is_err());
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert_eq!(fs::read_dir(folder.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_missing_folder_is_reported_before_rendering() {
        let error = check_output_path(Path::new("/no/such/folder/out.png")).unwrap_err();
        assert!(error.to_string().contains("does not exist"), "{error}");
    }
}
