//! ROS 2 bag directories (as `ros2 bag record` writes them): metadata.yaml and one or more
//! MCAP files, read in the order metadata.yaml lists them as one stream. sqlite3 storage is
//! not read (`ros2 bag convert` turns it into MCAP).

mod metadata;

pub use metadata::{parse_metadata, BagMetadata, MetadataError};

use super::csv_dataset::CALIBRATION_FILE;
use super::error::{Location, ReadError, ReadErrorKind};
use super::mcap::McapReader;
use super::ros::RosReadOptions;
use std::path::{Path, PathBuf};

/// The file that makes a directory a ROS 2 bag.
pub const METADATA_FILE: &str = "metadata.yaml";

/// Whether `dir` is a ROS 2 bag directory (it holds metadata.yaml).
pub fn is_ros2_bag(dir: &Path) -> bool {
    dir.is_dir() && dir.join(METADATA_FILE).is_file()
}

/// The MCAP files of the bag in `dir`, in order; errors for other storage, compression and
/// listed files that are missing.
pub fn bag_files(dir: &Path) -> Result<Vec<PathBuf>, ReadError> {
    let path = dir.join(METADATA_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| ReadError::io(&path, e))?;
    let m = parse_metadata(&text).map_err(|e| {
        let loc = if e.line > 0 { Location::Line(e.line) } else { Location::File };
        ReadError::new(&path, loc, ReadErrorKind::Invalid(e.message))
    })?;
    let unsupported = |what: String| ReadError::new(&path, Location::File, ReadErrorKind::Unsupported(what));
    match m.storage_identifier.as_str() {
        "mcap" => {}
        "sqlite3" => {
            return Err(unsupported("a ROS 2 bag with sqlite3 storage; convert with `ros2 bag convert` to mcap".into()))
        }
        other => return Err(unsupported(format!("ROS 2 bag storage `{other}` (mcap is read)"))),
    }
    if !m.compression_format.is_empty() {
        return Err(unsupported(format!(
            "a {}-compressed ROS 2 bag; decompress it with `ros2 bag decompress`",
            m.compression_format
        )));
    }
    if m.relative_file_paths.is_empty() {
        return Err(ReadError::new(&path, Location::File, ReadErrorKind::Invalid("no relative_file_paths".into())));
    }
    let files: Vec<PathBuf> = m.relative_file_paths.iter().map(|f| dir.join(f)).collect();
    if let Some(f) = files.iter().find(|f| !f.is_file()) {
        let msg = format!("relative_file_paths lists {}, which does not exist", f.display());
        return Err(ReadError::new(&path, Location::File, ReadErrorKind::Invalid(msg)));
    }
    Ok(files)
}

/// calibration.toml inside the bag directory, else beside it.
pub fn find_calibration(dir: &Path) -> Option<PathBuf> {
    let inside = dir.join(CALIBRATION_FILE);
    let beside = dir.parent().map(|p| p.join(CALIBRATION_FILE));
    std::iter::once(inside).chain(beside).find(|p| p.is_file())
}

/// Opens the ROS 2 bag in `dir` as one MCAP stream. Without `opts.calibration`, the
/// extrinsics come from calibration.toml inside the directory or beside it, if there is one.
pub fn open_ros2_bag(dir: impl AsRef<Path>, opts: &RosReadOptions) -> Result<McapReader, ReadError> {
    let dir = dir.as_ref();
    let files = bag_files(dir)?;
    let mut opts = opts.clone();
    if opts.calibration.is_none() {
        opts.calibration = find_calibration(dir);
    }
    McapReader::open_files(files, &opts)
}
