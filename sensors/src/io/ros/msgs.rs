//! The ROS messages we read and write, decoded from and encoded to either dialect, with their
//! type names, ROS 1 MD5 sums and full message definitions (as `rosbag record` and
//! `ros2 bag record` store them).

use super::wire::{Decoder, Dialect, Encoder, WireError};
use crate::io::pointcloud2::{PointCloud2, PointField};
use eskf::Time;

/// std_msgs/Header (seq only exists in ROS 1).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Header {
    pub seq: u32,
    pub stamp: Time,
    pub frame_id: String,
}

/// sensor_msgs/Imu, without the covariances (they are written as zeros / "unknown").
#[derive(Clone, Debug, PartialEq)]
pub struct ImuMsg {
    pub header: Header,
    /// x, y, z, w.
    pub orientation: [f64; 4],
    pub angular_velocity: [f64; 3],
    pub linear_acceleration: [f64; 3],
}

/// geometry_msgs/PoseStamped.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseStampedMsg {
    pub header: Header,
    pub position: [f64; 3],
    /// x, y, z, w.
    pub orientation: [f64; 4],
}

/// sensor_msgs/FluidPressure (a barometer's static air pressure).
#[derive(Clone, Debug, PartialEq)]
pub struct FluidPressureMsg {
    pub header: Header,
    /// Absolute pressure, Pa.
    pub fluid_pressure: f64,
    /// Pa²; 0 is "unknown".
    pub variance: f64,
}

/// The message types we know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MsgKind {
    Imu,
    PointCloud2,
    PoseStamped,
    Header,
    FluidPressure,
}

impl MsgKind {
    pub const ALL: [MsgKind; 5] =
        [MsgKind::Imu, MsgKind::PointCloud2, MsgKind::PoseStamped, MsgKind::Header, MsgKind::FluidPressure];

    /// ROS 1 type name, e.g. `sensor_msgs/Imu`.
    pub fn ros1_name(self) -> &'static str {
        match self {
            MsgKind::Imu => "sensor_msgs/Imu",
            MsgKind::PointCloud2 => "sensor_msgs/PointCloud2",
            MsgKind::PoseStamped => "geometry_msgs/PoseStamped",
            MsgKind::Header => "std_msgs/Header",
            MsgKind::FluidPressure => "sensor_msgs/FluidPressure",
        }
    }

    /// ROS 2 type name, e.g. `sensor_msgs/msg/Imu`.
    pub fn ros2_name(self) -> &'static str {
        match self {
            MsgKind::Imu => "sensor_msgs/msg/Imu",
            MsgKind::PointCloud2 => "sensor_msgs/msg/PointCloud2",
            MsgKind::PoseStamped => "geometry_msgs/msg/PoseStamped",
            MsgKind::Header => "std_msgs/msg/Header",
            MsgKind::FluidPressure => "sensor_msgs/msg/FluidPressure",
        }
    }

    /// Recognises either spelling.
    pub fn from_type_name(name: &str) -> Option<MsgKind> {
        Self::ALL.into_iter().find(|k| k.ros1_name() == name || k.ros2_name() == name)
    }

    pub fn md5sum(self) -> &'static str {
        match self {
            MsgKind::Imu => "6a62c6daae103f4ff57a132d6f95cec2",
            MsgKind::PointCloud2 => "1158d486dd51d683ce2f1be655c3c181",
            MsgKind::PoseStamped => "d3812c3cbc69362b77dc0b19b345f8f5",
            MsgKind::Header => "2176decaecbce78abc3b96ef049fabed",
            MsgKind::FluidPressure => "804dc5cea1c5306d6a2eb80b9833befe",
        }
    }

    /// The full definition with its dependencies, ROS 1 (`.msg` text, `MSG:` separated).
    pub fn definition(self, dialect: Dialect) -> String {
        let ros2 = matches!(dialect, Dialect::Cdr { .. });
        let header = if ros2 { HEADER2 } else { HEADER1 };
        let hname = "std_msgs/Header";
        let dep = |name: &str, text: &str| format!("{SEP}\nMSG: {name}\n{text}");
        match self {
            MsgKind::Imu => format!(
                "{IMU}{}{}{}",
                dep(hname, header),
                dep("geometry_msgs/Quaternion", QUATERNION),
                dep("geometry_msgs/Vector3", VECTOR3)
            ),
            MsgKind::PointCloud2 => format!("{CLOUD}{}{}", dep(hname, header), dep("sensor_msgs/PointField", FIELD)),
            MsgKind::PoseStamped => format!(
                "{POSE_STAMPED}{}{}{}{}",
                dep(hname, header),
                dep("geometry_msgs/Pose", POSE),
                dep("geometry_msgs/Point", POINT),
                dep("geometry_msgs/Quaternion", QUATERNION)
            ),
            MsgKind::Header => header.to_string(),
            MsgKind::FluidPressure => format!("{FLUID_PRESSURE}{}", dep(hname, header)),
        }
    }
}

const SEP: &str = "================================================================================";
const HEADER1: &str = "uint32 seq\ntime stamp\nstring frame_id\n";
const HEADER2: &str = "builtin_interfaces/Time stamp\nstring frame_id\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const IMU: &str = "Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n";
const QUATERNION: &str = "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
const VECTOR3: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const POINT: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const POSE: &str = "Point position\nQuaternion orientation\n";
const POSE_STAMPED: &str = "Header header\nPose pose\n";
const CLOUD: &str = "Header header\nuint32 height\nuint32 width\nPointField[] fields\nbool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n";
const FLUID_PRESSURE: &str = "Header header\nfloat64 fluid_pressure\nfloat64 variance\n";
const FIELD: &str = "uint8 INT8    = 1\nuint8 UINT8   = 2\nuint8 INT16   = 3\nuint8 UINT16  = 4\nuint8 INT32   = 5\nuint8 UINT32  = 6\nuint8 FLOAT32 = 7\nuint8 FLOAT64 = 8\nstring name\nuint32 offset\nuint8  datatype\nuint32 count\n";

/// Decodes a std_msgs/Header.
pub fn decode_header(d: &mut Decoder) -> Result<Header, WireError> {
    let seq = if d.dialect == Dialect::Ros1 { d.u32()? } else { 0 };
    Ok(Header { seq, stamp: d.time()?, frame_id: d.string()? })
}

pub fn encode_header(e: &mut Encoder, h: &Header) {
    if e.dialect == Dialect::Ros1 {
        e.u32(h.seq);
    }
    e.time(h.stamp);
    e.string(&h.frame_id);
}

fn f64s<const N: usize>(d: &mut Decoder) -> Result<[f64; N], WireError> {
    let mut a = [0.0; N];
    for v in a.iter_mut() {
        *v = d.f64()?;
    }
    Ok(a)
}

/// Decodes a sensor_msgs/Imu (the covariances are read and dropped).
pub fn decode_imu(d: &mut Decoder) -> Result<ImuMsg, WireError> {
    let header = decode_header(d)?;
    let orientation = f64s::<4>(d)?;
    f64s::<9>(d)?;
    let angular_velocity = f64s::<3>(d)?;
    f64s::<9>(d)?;
    let linear_acceleration = f64s::<3>(d)?;
    f64s::<9>(d)?;
    Ok(ImuMsg { header, orientation, angular_velocity, linear_acceleration })
}

pub fn encode_imu(e: &mut Encoder, m: &ImuMsg) {
    encode_header(e, &m.header);
    m.orientation.iter().for_each(|v| e.f64(*v));
    // orientation_covariance[0] = -1: "no orientation estimate" (REP-145 / sensor_msgs/Imu doc).
    e.f64(-1.0);
    (0..8).for_each(|_| e.f64(0.0));
    m.angular_velocity.iter().for_each(|v| e.f64(*v));
    (0..9).for_each(|_| e.f64(0.0));
    m.linear_acceleration.iter().for_each(|v| e.f64(*v));
    (0..9).for_each(|_| e.f64(0.0));
}

/// Decodes a geometry_msgs/PoseStamped.
pub fn decode_pose_stamped(d: &mut Decoder) -> Result<PoseStampedMsg, WireError> {
    Ok(PoseStampedMsg { header: decode_header(d)?, position: f64s::<3>(d)?, orientation: f64s::<4>(d)? })
}

pub fn encode_pose_stamped(e: &mut Encoder, m: &PoseStampedMsg) {
    encode_header(e, &m.header);
    m.position.iter().chain(m.orientation.iter()).for_each(|v| e.f64(*v));
}

/// Decodes a sensor_msgs/FluidPressure.
pub fn decode_fluid_pressure(d: &mut Decoder) -> Result<FluidPressureMsg, WireError> {
    Ok(FluidPressureMsg { header: decode_header(d)?, fluid_pressure: d.f64()?, variance: d.f64()? })
}

pub fn encode_fluid_pressure(e: &mut Encoder, m: &FluidPressureMsg) {
    encode_header(e, &m.header);
    e.f64(m.fluid_pressure);
    e.f64(m.variance);
}

/// Decodes a sensor_msgs/PointCloud2 (its points are read by [`PointCloud2::radar_points`]).
pub fn decode_pointcloud2(d: &mut Decoder) -> Result<PointCloud2, WireError> {
    let header = decode_header(d)?;
    let height = d.u32()?;
    let width = d.u32()?;
    let n = d.len(9)?;
    let mut fields = Vec::with_capacity(n);
    for _ in 0..n {
        fields.push(PointField { name: d.string()?, offset: d.u32()?, datatype: d.u8()?, count: d.u32()? });
    }
    let is_bigendian = d.bool()?;
    let point_step = d.u32()?;
    let row_step = d.u32()?;
    let len = d.len(1)?;
    let data = d.bytes(len)?.to_vec();
    let is_dense = d.bool()?;
    Ok(PointCloud2 { header, height, width, fields, is_bigendian, point_step, row_step, data, is_dense })
}

pub fn encode_pointcloud2(e: &mut Encoder, m: &PointCloud2) {
    encode_header(e, &m.header);
    e.u32(m.height);
    e.u32(m.width);
    e.u32(m.fields.len() as u32);
    for f in &m.fields {
        e.string(&f.name);
        e.u32(f.offset);
        e.u8(f.datatype);
        e.u32(f.count);
    }
    e.bool(m.is_bigendian);
    e.u32(m.point_step);
    e.u32(m.row_step);
    e.bytes(&m.data);
    e.bool(m.is_dense);
}
