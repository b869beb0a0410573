//! The part of a ROS 2 bag's metadata.yaml (as `ros2 bag record` writes it) that says which
//! files hold the messages: `storage_identifier`, `compression_format` and
//! `relative_file_paths`. A minimal line-based reader of that layout, not a YAML parser:
//! block lists (`- item`, at the key's indentation or deeper) and flow lists (`[a, b]`) of
//! plain or quoted scalars.

/// What we read of metadata.yaml.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagMetadata {
    /// `mcap` or `sqlite3`.
    pub storage_identifier: String,
    /// Empty when the bag is not compressed.
    pub compression_format: String,
    /// The bag's files, relative to its directory, in recording order.
    pub relative_file_paths: Vec<String>,
}

/// A problem with metadata.yaml: its 1-based line (0: the file as a whole) and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct MetadataError {
    pub line: u64,
    pub message: String,
}

fn indent(line: &str) -> usize {
    line.len() - line.trim_start().len()
}

/// A scalar without its quotes ('' in single quotes is a quote).
fn unquote(v: &str) -> String {
    let v = v.trim();
    if v.len() >= 2 && v.starts_with('\'') && v.ends_with('\'') {
        v[1..v.len() - 1].replace("''", "'")
    } else if v.len() >= 2 && v.starts_with('"') && v.ends_with('"') {
        v[1..v.len() - 1].to_string()
    } else {
        v.to_string()
    }
}

/// The value of the first line `key: value` (at any depth), with its 0-based line index.
fn find_key<'a>(lines: &[&'a str], key: &str) -> Option<(usize, &'a str)> {
    lines.iter().enumerate().find_map(|(i, l)| {
        let rest = l.trim_start().strip_prefix(key)?.strip_prefix(':')?;
        (rest.is_empty() || rest.starts_with(' ')).then_some((i, rest.trim()))
    })
}

/// The list under the key at line `at`: flow `[a, b]` on the line, or the block items below.
fn list(lines: &[&str], at: usize, value: &str) -> Result<Vec<String>, MetadataError> {
    if let Some(inner) = value.strip_prefix('[') {
        let inner = inner.strip_suffix(']').ok_or_else(|| MetadataError {
            line: at as u64 + 1,
            message: "relative_file_paths: a flow list without its closing `]`".into(),
        })?;
        return Ok(inner.split(',').map(unquote).filter(|s| !s.is_empty()).collect());
    }
    if !value.is_empty() {
        return Err(MetadataError {
            line: at as u64 + 1,
            message: format!("relative_file_paths: expected a list, found `{value}`"),
        });
    }
    let key_indent = indent(lines[at]);
    let mut items = Vec::new();
    for l in &lines[at + 1..] {
        let t = l.trim_start();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        match t.strip_prefix("- ").or(if t == "-" { Some("") } else { None }) {
            Some(item) if indent(l) >= key_indent => items.push(unquote(item)),
            _ => break,
        }
    }
    Ok(items)
}

/// Reads the fields of [`BagMetadata`] from the text of metadata.yaml.
pub fn parse_metadata(text: &str) -> Result<BagMetadata, MetadataError> {
    let lines: Vec<&str> = text.lines().collect();
    if find_key(&lines, "rosbag2_bagfile_information").is_none() {
        return Err(MetadataError { line: 0, message: "no `rosbag2_bagfile_information`: not a ROS 2 bag".into() });
    }
    let missing = |k: &str| MetadataError { line: 0, message: format!("no `{k}`") };
    let (_, storage) = find_key(&lines, "storage_identifier").ok_or_else(|| missing("storage_identifier"))?;
    let compression = find_key(&lines, "compression_format").map(|(_, v)| unquote(v)).unwrap_or_default();
    let (at, value) = find_key(&lines, "relative_file_paths").ok_or_else(|| missing("relative_file_paths"))?;
    Ok(BagMetadata {
        storage_identifier: unquote(storage),
        compression_format: compression,
        relative_file_paths: list(&lines, at, value)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// As `ros2 bag record` (Humble) writes it: list items indented below their key.
    const RECORDED: &str = "\
rosbag2_bagfile_information:
  version: 5
  storage_identifier: mcap
  duration:
    nanoseconds: 2000000000
  topics_with_message_count:
    - topic_metadata:
        name: /imu
        type: sensor_msgs/msg/Imu
        serialization_format: cdr
        offered_qos_profiles: \"\"
      message_count: 400
  compression_format: \"\"
  compression_mode: \"\"
  relative_file_paths:
    - run_0.mcap
    - run_1.mcap
  files:
    - path: run_0.mcap
      message_count: 200
";

    #[test]
    fn reads_a_recorded_metadata_file() {
        let m = parse_metadata(RECORDED).unwrap();
        assert_eq!(m.storage_identifier, "mcap");
        assert_eq!(m.compression_format, "");
        assert_eq!(m.relative_file_paths, ["run_0.mcap", "run_1.mcap"]);
    }

    #[test]
    fn items_at_the_key_indentation_quotes_and_flow_lists() {
        // As rosbags (PyYAML) writes it: items at the key's indentation, '' for empty.
        let text = "rosbag2_bagfile_information:\n  compression_format: ''\n  relative_file_paths:\n  - 'a b.mcap'\n  - \"c.mcap\"\n  ros_distro: rosbags\n  storage_identifier: sqlite3\n";
        let m = parse_metadata(text).unwrap();
        assert_eq!(m.relative_file_paths, ["a b.mcap", "c.mcap"]);
        assert_eq!(m.storage_identifier, "sqlite3");
        let flow =
            "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths: [x_0.mcap, 'x_1.mcap']\n";
        assert_eq!(parse_metadata(flow).unwrap().relative_file_paths, ["x_0.mcap", "x_1.mcap"]);
    }

    #[test]
    fn what_is_missing_is_said() {
        let e = parse_metadata("foo: 1\n").unwrap_err();
        assert!(e.message.contains("not a ROS 2 bag"), "{e}");
        let e = parse_metadata("rosbag2_bagfile_information:\n  relative_file_paths:\n  - a.mcap\n").unwrap_err();
        assert!(e.message.contains("storage_identifier"), "{e}");
        let bad = "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths: a.mcap\n";
        assert_eq!(parse_metadata(bad).unwrap_err().line, 3);
    }
}
