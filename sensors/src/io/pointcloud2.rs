//! sensor_msgs/PointCloud2: field lookup by name, every datatype, either endianness, strided
//! rows, NaN points skipped and counted; and the two layouts we write.

use crate::data::RadarPoint;
use crate::io::ros::msgs::Header;
use nalgebra::Vector3;

pub const INT8: u8 = 1;
pub const UINT8: u8 = 2;
pub const INT16: u8 = 3;
pub const UINT16: u8 = 4;
pub const INT32: u8 = 5;
pub const UINT32: u8 = 6;
pub const FLOAT32: u8 = 7;
pub const FLOAT64: u8 = 8;

/// sensor_msgs/PointField.
#[derive(Clone, Debug, PartialEq)]
pub struct PointField {
    pub name: String,
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

/// sensor_msgs/PointCloud2.
#[derive(Clone, Debug, PartialEq)]
pub struct PointCloud2 {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub fields: Vec<PointField>,
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    pub data: Vec<u8>,
    pub is_dense: bool,
}

/// Doppler field names tried in order when none is given: the TI mmWave ROS driver
/// (ti_mmwave_rospkg) says `velocity`.
pub const DOPPLER_FIELDS: [&str; 3] = ["velocity", "doppler", "v_doppler"];
/// Intensity field names tried in order.
pub const INTENSITY_FIELDS: [&str; 2] = ["intensity", "snr"];

/// Which fields to read.
#[derive(Clone, Debug, Default)]
pub struct FieldNames {
    /// The Doppler field; `None` tries [`DOPPLER_FIELDS`].
    pub doppler: Option<String>,
    /// The intensity field; `None` tries [`INTENSITY_FIELDS`] (absent is fine).
    pub intensity: Option<String>,
}

/// Why the points of a cloud cannot be read: which field or size is inconsistent.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PointCloudError {
    /// A field's datatype is none of sensor_msgs/PointField's eight.
    #[error("field `{field}` has unknown datatype {datatype}")]
    UnknownDatatype {
        /// The field's name.
        field: String,
        /// Its datatype code.
        datatype: u8,
    },
    /// A field with no element.
    #[error("field `{field}` has count 0")]
    ZeroCount {
        /// The field's name.
        field: String,
    },
    /// A field that reaches past the end of a point.
    #[error("field `{field}` (offset {offset}, {size} bytes) does not fit in point_step {point_step}")]
    FieldOutsidePoint {
        /// The field's name.
        field: String,
        /// Its offset in the point, bytes.
        offset: u32,
        /// Its size, bytes.
        size: usize,
        /// The size of a point, bytes.
        point_step: u32,
    },
    /// A field that is needed (x, y, z, or one named in [`FieldNames`]) is not in the cloud.
    #[error("no field `{field}` (fields: {})", fields.join(", "))]
    MissingField {
        /// The field looked for.
        field: String,
        /// The cloud's fields.
        fields: Vec<String>,
    },
    /// No field has any of the [`DOPPLER_FIELDS`] names, and none was named.
    #[error(
        "no Doppler field (tried {}; fields: {}); name it with the doppler field option",
        DOPPLER_FIELDS.join(", "),
        fields.join(", ")
    )]
    NoDopplerField {
        /// The cloud's fields.
        fields: Vec<String>,
    },
    /// Points of zero size in a cloud that has points.
    #[error("point_step is 0")]
    ZeroPointStep,
    /// A row shorter than its points.
    #[error("row_step {row_step} is less than width {width} x point_step {point_step}")]
    RowTooShort {
        /// Bytes per row.
        row_step: u32,
        /// Points per row.
        width: u32,
        /// Bytes per point.
        point_step: u32,
    },
    /// Fewer data bytes than the rows need.
    #[error(
        "data has {len} bytes, height {height} x row_step {row_step} (width {width}, point_step {point_step}) \
         needs {needed}"
    )]
    DataTooShort {
        /// Bytes of data.
        len: usize,
        /// Rows.
        height: u32,
        /// Bytes per row.
        row_step: u32,
        /// Points per row.
        width: u32,
        /// Bytes per point.
        point_step: u32,
        /// Bytes the rows need.
        needed: usize,
    },
}

#[derive(Clone, Copy)]
struct Accessor {
    offset: usize,
    datatype: u8,
}

fn size_of(datatype: u8) -> Option<usize> {
    Some(match datatype {
        INT8 | UINT8 => 1,
        INT16 | UINT16 => 2,
        INT32 | UINT32 | FLOAT32 => 4,
        FLOAT64 => 8,
        _ => return None,
    })
}

impl Accessor {
    fn read(self, point: &[u8], big: bool) -> f64 {
        let b = &point[self.offset..];
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let mut a = [0u8; $n];
                a.copy_from_slice(&b[..$n]);
                (if big { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
            }};
        }
        match self.datatype {
            INT8 => b[0] as i8 as f64,
            UINT8 => b[0] as f64,
            INT16 => num!(i16, 2),
            UINT16 => num!(u16, 2),
            INT32 => num!(i32, 4),
            UINT32 => num!(u32, 4),
            FLOAT32 => num!(f32, 4),
            _ => num!(f64, 8),
        }
    }
}

/// Points decoded from one cloud.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecodedPoints {
    pub points: Vec<RadarPoint>,
    /// Points skipped for a NaN or infinite x, y, z or Doppler.
    pub non_finite_skipped: usize,
}

impl PointCloud2 {
    fn accessor(&self, name: &str) -> Result<Option<Accessor>, PointCloudError> {
        let Some(f) = self.fields.iter().find(|f| f.name == name) else { return Ok(None) };
        let size = size_of(f.datatype)
            .ok_or_else(|| PointCloudError::UnknownDatatype { field: name.into(), datatype: f.datatype })?;
        if f.count == 0 {
            return Err(PointCloudError::ZeroCount { field: name.into() });
        }
        if f.offset as usize + size > self.point_step as usize {
            return Err(PointCloudError::FieldOutsidePoint {
                field: name.into(),
                offset: f.offset,
                size,
                point_step: self.point_step,
            });
        }
        Ok(Some(Accessor { offset: f.offset as usize, datatype: f.datatype }))
    }

    fn field_names(&self) -> Vec<String> {
        self.fields.iter().map(|f| f.name.clone()).collect()
    }

    /// Decodes the points; an error says what is inconsistent (missing fields, sizes).
    pub fn radar_points(&self, names: &FieldNames) -> Result<DecodedPoints, PointCloudError> {
        let req = |n: &str| {
            self.accessor(n)?
                .ok_or_else(|| PointCloudError::MissingField { field: n.into(), fields: self.field_names() })
        };
        let (x, y, z) = (req("x")?, req("y")?, req("z")?);
        let doppler = match &names.doppler {
            Some(n) => req(n)?,
            None => {
                let mut found = None;
                for n in DOPPLER_FIELDS {
                    if let Some(a) = self.accessor(n)? {
                        found = Some(a);
                        break;
                    }
                }
                found.ok_or_else(|| PointCloudError::NoDopplerField { fields: self.field_names() })?
            }
        };
        let intensity = match &names.intensity {
            Some(n) => Some(req(n)?),
            None => {
                let mut found = None;
                for n in INTENSITY_FIELDS {
                    if let Some(a) = self.accessor(n)? {
                        found = Some(a);
                        break;
                    }
                }
                found
            }
        };
        let (w, h) = (self.width as usize, self.height as usize);
        let step = self.point_step as usize;
        let row = self.row_step as usize;
        if w * h > 0 && step == 0 {
            return Err(PointCloudError::ZeroPointStep);
        }
        if w.checked_mul(step).is_none_or(|n| n > row) && h > 0 && w > 0 {
            return Err(PointCloudError::RowTooShort {
                row_step: self.row_step,
                width: self.width,
                point_step: self.point_step,
            });
        }
        let needed = if w * h == 0 { 0 } else { (h - 1).saturating_mul(row).saturating_add(w * step) };
        if needed > self.data.len() {
            return Err(PointCloudError::DataTooShort {
                len: self.data.len(),
                height: self.height,
                row_step: self.row_step,
                width: self.width,
                point_step: self.point_step,
                needed,
            });
        }
        let big = self.is_bigendian;
        let mut out = DecodedPoints { points: Vec::with_capacity(w * h), non_finite_skipped: 0 };
        for r in 0..h {
            for c in 0..w {
                let start = r * row + c * step;
                let p = &self.data[start..start + step];
                let pos = Vector3::new(x.read(p, big), y.read(p, big), z.read(p, big));
                let d = doppler.read(p, big);
                if !(pos.iter().all(|v| v.is_finite()) && d.is_finite()) {
                    out.non_finite_skipped += 1;
                    continue;
                }
                let intensity = intensity.map(|a| a.read(p, big)).filter(|v| v.is_finite());
                out.points.push(RadarPoint { position: pos, doppler: d, intensity });
            }
        }
        Ok(out)
    }
}

/// The point layouts we write.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CloudLayout {
    /// The TI mmWave ROS driver's: x, y, z, intensity, velocity as FLOAT32 at offsets
    /// 0, 4, 8, 16, 20, point_step 32 (PCL's padded PointXYZI plus velocity).
    #[default]
    TiMmwave,
    /// Packed FLOAT32 x, y, z, doppler, intensity at 0, 4, 8, 12, 16, point_step 20.
    Plain,
}

fn field(name: &str, offset: u32) -> PointField {
    PointField { name: name.into(), offset, datatype: FLOAT32, count: 1 }
}

/// Builds a one-row cloud of `points` (intensity written as 0 where absent).
pub fn build_cloud(header: Header, points: &[RadarPoint], layout: CloudLayout) -> PointCloud2 {
    let (fields, step, offs) = match layout {
        CloudLayout::TiMmwave => (
            vec![field("x", 0), field("y", 4), field("z", 8), field("intensity", 16), field("velocity", 20)],
            32usize,
            [0usize, 4, 8, 20, 16],
        ),
        CloudLayout::Plain => (
            vec![field("x", 0), field("y", 4), field("z", 8), field("doppler", 12), field("intensity", 16)],
            20,
            [0, 4, 8, 12, 16],
        ),
    };
    let mut data = vec![0u8; step * points.len()];
    for (i, p) in points.iter().enumerate() {
        let vals = [p.position.x, p.position.y, p.position.z, p.doppler, p.intensity.unwrap_or(0.0)];
        for (v, o) in vals.iter().zip(offs) {
            let at = i * step + o;
            data[at..at + 4].copy_from_slice(&(*v as f32).to_le_bytes());
        }
    }
    PointCloud2 {
        header,
        height: 1,
        width: points.len() as u32,
        fields,
        is_bigendian: false,
        point_step: step as u32,
        row_step: (step * points.len()) as u32,
        data,
        is_dense: true,
    }
}
