//! The dataset directory writer: the inverse of [`super::DatasetReader`], so any recording can be
//! converted to a directory (and its ground truth to TUM for evo).

use super::calibration_toml::write_calibration;
use super::csv_dataset::{BARO_FILE, CALIBRATION_FILE, GROUND_TRUTH_FILE, IMU_FILE, RADAR_FILE};
use super::error::{WriteError, WriteErrorKind};
use super::tum::TumWriter;
use crate::data::{BaroSample, Extrinsics, Record};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Options of [`DatasetWriter`].
#[derive(Clone, Debug, Default)]
pub struct DatasetWriteOptions {
    /// Write an `intensity` column in radar.csv (empty where a point has none).
    pub intensity: bool,
}

/// Writes records into a dataset directory. groundtruth.tum and baro.csv are created with the
/// first record of their kind; calibration.toml by [`DatasetWriter::write_extrinsics`].
pub struct DatasetWriter {
    dir: PathBuf,
    imu: BufWriter<File>,
    radar: BufWriter<File>,
    gt: Option<TumWriter>,
    baro: Option<BufWriter<File>>,
    intensity: bool,
}

fn create(path: &Path) -> Result<BufWriter<File>, WriteError> {
    File::create(path).map(BufWriter::new).map_err(|e| WriteError::new(path, e))
}

impl DatasetWriter {
    /// Creates the directory (if needed) and the two required files with their headers.
    pub fn create(dir: impl AsRef<Path>, opts: &DatasetWriteOptions) -> Result<Self, WriteError> {
        let dir = dir.as_ref().to_path_buf();
        std::fs::create_dir_all(&dir).map_err(|e| WriteError::new(&dir, e))?;
        let mut imu = create(&dir.join(IMU_FILE))?;
        let mut radar = create(&dir.join(RADAR_FILE))?;
        imu.write_all(b"t,ax,ay,az,wx,wy,wz\n").map_err(|e| WriteError::new(dir.join(IMU_FILE), e))?;
        let rh: &[u8] = if opts.intensity { b"t,x,y,z,doppler,intensity\n" } else { b"t,x,y,z,doppler\n" };
        radar.write_all(rh).map_err(|e| WriteError::new(dir.join(RADAR_FILE), e))?;
        Ok(DatasetWriter { dir, imu, radar, gt: None, baro: None, intensity: opts.intensity })
    }

    pub fn write_extrinsics(&mut self, e: &Extrinsics) -> Result<(), WriteError> {
        write_calibration(self.dir.join(CALIBRATION_FILE), e)
    }

    /// Writes one record. Values must be finite: the reader rejects NaN and infinities.
    pub fn write(&mut self, r: &Record) -> Result<(), WriteError> {
        match r {
            Record::Imu(s) => {
                let v = [s.accel.x, s.accel.y, s.accel.z, s.gyro.x, s.gyro.y, s.gyro.z];
                self.check(IMU_FILE, &v, r)?;
                writeln!(self.imu, "{},{:?},{:?},{:?},{:?},{:?},{:?}", s.t, v[0], v[1], v[2], v[3], v[4], v[5])
                    .map_err(|e| WriteError::new(self.dir.join(IMU_FILE), e))
            }
            Record::Radar(scan) => {
                for p in &scan.points {
                    let v = [p.position.x, p.position.y, p.position.z, p.doppler, p.intensity.unwrap_or(0.0)];
                    self.check(RADAR_FILE, &v, r)?;
                    let res = if self.intensity {
                        let i = p.intensity.map(|i| format!("{i:?}")).unwrap_or_default();
                        writeln!(self.radar, "{},{:?},{:?},{:?},{:?},{}", scan.t, v[0], v[1], v[2], v[3], i)
                    } else {
                        writeln!(self.radar, "{},{:?},{:?},{:?},{:?}", scan.t, v[0], v[1], v[2], v[3])
                    };
                    res.map_err(|e| WriteError::new(self.dir.join(RADAR_FILE), e))?;
                }
                Ok(())
            }
            Record::GroundTruth(p) => {
                if self.gt.is_none() {
                    self.gt = Some(TumWriter::create(self.dir.join(GROUND_TRUTH_FILE))?);
                }
                self.gt.as_mut().expect("created above").write(p)
            }
            Record::Baro(b) => self.write_baro(b, r),
        }
    }

    fn write_baro(&mut self, b: &BaroSample, r: &Record) -> Result<(), WriteError> {
        self.check(BARO_FILE, &[b.pressure_pa], r)?;
        if b.pressure_pa <= 0.0 {
            let msg = format!("record at t={} has a pressure of {} Pa, not positive", b.t, b.pressure_pa);
            return Err(WriteError::invalid(self.dir.join(BARO_FILE), msg));
        }
        let path = self.dir.join(BARO_FILE);
        if self.baro.is_none() {
            let mut w = create(&path)?;
            w.write_all(b"t,pressure\n").map_err(|e| WriteError::new(&path, e))?;
            self.baro = Some(w);
        }
        let w = self.baro.as_mut().expect("created above");
        writeln!(w, "{},{:?}", b.t, b.pressure_pa).map_err(|e| WriteError::new(&path, e))
    }

    fn check(&self, file: &str, v: &[f64], r: &Record) -> Result<(), WriteError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(WriteError::new(
                self.dir.join(file),
                WriteErrorKind::Invalid(format!("record at t={} has a non-finite value", r.time())),
            ))
        }
    }

    /// Flushes every file.
    pub fn finish(mut self) -> Result<(), WriteError> {
        self.imu.flush().map_err(|e| WriteError::new(self.dir.join(IMU_FILE), e))?;
        self.radar.flush().map_err(|e| WriteError::new(self.dir.join(RADAR_FILE), e))?;
        if let Some(b) = self.baro.as_mut() {
            b.flush().map_err(|e| WriteError::new(self.dir.join(BARO_FILE), e))?;
        }
        if let Some(g) = self.gt.take() {
            g.finish()?;
        }
        Ok(())
    }
}
