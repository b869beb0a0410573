//! How much of a calibration error is the one IMU noise a recording happened to have? A
//! copy of a simulated dataset directory with its IMU's white noise drawn again: the
//! truth's specific force and rate plus the truth's biases (the independent simulator's
//! groundtruth_full.csv: `fx fy fz`, `wx wy wz`, `bax bay baz`, `bgx bgy bgz`), plus fresh
//! Gaussian noise of the recording's own level per axis (measured against the same truth),
//! radar.csv, baro.csv and calibration.toml copied as they are. Running the estimator on
//! a few such copies separates what the data can tell from what one draw did
//! (docs/rio.md, "A calibration far from its prior").
//!
//!     cargo run --release --example imu_redraw -- ../shared/data/flight-b OUT --seed 1
//!
//! `--calibration FILE` writes FILE as the copy's calibration.toml (e.g. the truth's).

use sensors::trajectory::GaussianRng;
use std::error::Error;
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, Box<dyn Error>>;

/// A CSV file with a header, as rows of numbers.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Result<Table> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines();
        let header = lines.next().ok_or(format!("{}: empty", path.display()))?.split(',').map(String::from).collect();
        let rows = lines
            .enumerate()
            .map(|(k, l)| {
                l.split(',')
                    .map(|c| c.trim().parse::<f64>().map_err(|e| format!("{}:{}: {e}", path.display(), k + 2).into()))
                    .collect::<Result<Vec<f64>>>()
            })
            .collect::<Result<_>>()?;
        Ok(Table { header, rows })
    }

    /// The columns `names`, row by row.
    fn columns(&self, names: &[&str]) -> Result<Vec<Vec<f64>>> {
        let idx: Vec<usize> = names
            .iter()
            .map(|n| self.header.iter().position(|h| h == n).ok_or(format!("no column {n}")))
            .collect::<std::result::Result<_, _>>()?;
        Ok(self.rows.iter().map(|r| idx.iter().map(|&i| r[i]).collect()).collect())
    }
}

const SIGNALS: [&str; 7] = ["t", "fx", "fy", "fz", "wx", "wy", "wz"];
const BIASES: [&str; 6] = ["bax", "bay", "baz", "bgx", "bgy", "bgz"];
const IMU: [&str; 7] = ["t", "ax", "ay", "az", "wx", "wy", "wz"];

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1));
    let (Some(src), Some(out)) = (args.first().map(PathBuf::from), args.get(1).map(PathBuf::from)) else {
        return Err("usage: imu_redraw SRC OUT [--seed N] [--calibration FILE]".into());
    };
    let seed: u64 = value("--seed").map_or(Ok(1), |s| s.parse())?;
    let truth = Table::read(&src.join("groundtruth_full.csv"))?;
    let (signals, biases) = (truth.columns(&SIGNALS)?, truth.columns(&BIASES)?);
    let recorded = Table::read(&src.join("imu.csv"))?.columns(&IMU)?;
    if recorded.len() != signals.len() || recorded.iter().zip(&signals).any(|(r, s)| (r[0] - s[0]).abs() > 1e-6) {
        return Err("imu.csv and groundtruth_full.csv are not sampled at the same times".into());
    }
    // The recording's noise per axis: its samples against the truth plus biases.
    let residual = |r: &[f64], s: &[f64], b: &[f64], k: usize| r[k + 1] - s[k + 1] - b[k];
    let sigma: Vec<f64> = (0..6)
        .map(|k| {
            let n = recorded.len() as f64;
            let sq: f64 =
                recorded.iter().zip(&signals).zip(&biases).map(|((r, s), b)| residual(r, s, b, k).powi(2)).sum();
            (sq / n).sqrt()
        })
        .collect();
    println!("noise per sample: accelerometer {:.4?} m/s², gyro {:.5?} rad/s", &sigma[..3], &sigma[3..]);
    std::fs::create_dir_all(&out)?;
    let mut rng = GaussianRng::new(seed);
    let mut csv = String::from("t,ax,ay,az,wx,wy,wz\n");
    for (s, b) in signals.iter().zip(&biases) {
        let cells: Vec<String> = (0..6).map(|k| format!("{:.9}", s[k + 1] + b[k] + sigma[k] * rng.normal())).collect();
        csv.push_str(&format!("{:.6},{}\n", s[0], cells.join(",")));
    }
    std::fs::write(out.join("imu.csv"), csv)?;
    for file in ["radar.csv", "baro.csv"] {
        if src.join(file).exists() {
            std::fs::copy(src.join(file), out.join(file))?;
        }
    }
    let calibration = value("--calibration").map_or(src.join("calibration.toml"), PathBuf::from);
    std::fs::copy(&calibration, out.join("calibration.toml")).map_err(|e| format!("{}: {e}", calibration.display()))?;
    println!("wrote {} (seed {seed})", out.display());
    Ok(())
}
