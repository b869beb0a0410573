//! `{stage}.csv` of a run's output folder for each sensor stage (barometer.csv): one row
//! per sample, what the stage did with it (docs/cli.md lists the columns): `t`,
//! `accepted`, `rejected`, `ms`, the stage's named figures, and its note.

use super::error::{CliError, CliResult};
use rio::estimator::SampleReport;
use std::io::Write;
use std::path::Path;

/// Writes one file per sensor stage in `samples` into `dir`; returns their names.
pub fn write_samples_csv(dir: &Path, samples: &[SampleReport]) -> CliResult<Vec<String>> {
    let mut names: Vec<&'static str> = samples.iter().map(|s| s.stage.name).collect();
    names.sort_unstable();
    names.dedup();
    let mut files = Vec::new();
    for name in names {
        let file = format!("{name}.csv");
        let of_stage: Vec<&SampleReport> = samples.iter().filter(|s| s.stage.name == name).collect();
        write_stage(&dir.join(&file), &of_stage)?;
        files.push(file);
    }
    Ok(files)
}

fn write_stage(path: &Path, samples: &[&SampleReport]) -> CliResult<()> {
    let fail = |e: std::io::Error| CliError::input(format!("{}: cannot write: {e}", path.display()));
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(fail)?);
    let keys: Vec<&'static str> =
        samples.iter().flat_map(|s| s.stage.values.iter().map(|(k, _)| *k)).fold(Vec::new(), |mut keys, k| {
            if !keys.contains(&k) {
                keys.push(k);
            }
            keys
        });
    let header: Vec<&str> = ["t", "accepted", "rejected", "ms"].into_iter().chain(keys.iter().copied()).collect();
    writeln!(out, "{},note", header.join(",")).map_err(fail)?;
    for s in samples {
        let st = &s.stage;
        let mut cells = vec![
            s.t.to_string(),
            st.updates.accepted.to_string(),
            st.updates.rejected.to_string(),
            format!("{:.4}", st.seconds * 1e3),
        ];
        cells.extend(keys.iter().map(|k| st.value(k).map_or(String::new(), |v| format!("{v:.5}"))));
        let note = st.note.clone().or_else(|| st.warnings.first().map(ToString::to_string));
        cells.push(note.map_or(String::new(), |n| format!("\"{}\"", n.replace('"', "\"\""))));
        writeln!(out, "{}", cells.join(",")).map_err(fail)?;
    }
    out.flush().map_err(fail)
}
