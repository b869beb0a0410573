//! Options shared by the ROS 1 bag and MCAP readers and writers.

use crate::io::ordering::DEFAULT_REORDER_WINDOW_NS;
use crate::io::pointcloud2::{CloudLayout, FieldNames};
use nalgebra::{Matrix3, Vector3};
use std::path::PathBuf;

/// Where a message's time comes from.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum StampSource {
    /// The header stamp, unless the first message's stamp is zero: then the trigger topic if
    /// there is one, else the record (log) time. The choice is reported as a warning.
    #[default]
    Auto,
    Header,
    /// The time the message was recorded (ROS 1 record time, MCAP log_time).
    RecordTime,
    /// The stamp of the latest std_msgs/Header on the trigger topic (radar only).
    Trigger,
}

/// Which trigger a point cloud timed by a trigger topic belongs to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TriggerFrame {
    /// `Previous` when the clouds' header stamps are zero and their times come from a trigger
    /// topic (the ti_mmwave_rospkg signature), else `Latest`. The choice is reported as
    /// `Warning::TriggerFrameChosen`.
    #[default]
    Auto,
    /// The latest trigger received before the cloud.
    Latest,
    /// The trigger before that: for a driver that publishes a frame only once the next one has
    /// begun (ti_mmwave_rospkg hands a frame to its parser when it sees the next frame's magic
    /// word), so the cloud after trigger k is frame k-1's.
    Previous,
}

/// The radar driver's point frame, mapped into ours (x forward, y left, z up).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum RadarFrame {
    /// Already x forward, y left, z up (REP-103).
    #[default]
    XForwardYLeftZUp,
    /// x right, y forward, z up (TI mmWave sensor coordinates): ours = (y, -x, z).
    XRightYForwardZUp,
    /// Any rotation: p_ours = R * p_driver.
    Rotation(Matrix3<f64>),
}

impl RadarFrame {
    pub fn to_ours(&self, p: Vector3<f64>) -> Vector3<f64> {
        match self {
            RadarFrame::XForwardYLeftZUp => p,
            RadarFrame::XRightYForwardZUp => Vector3::new(p.y, -p.x, p.z),
            RadarFrame::Rotation(r) => r * p,
        }
    }

    pub fn from_ours(&self, p: Vector3<f64>) -> Vector3<f64> {
        match self {
            RadarFrame::XForwardYLeftZUp => p,
            RadarFrame::XRightYForwardZUp => Vector3::new(-p.y, p.x, p.z),
            RadarFrame::Rotation(r) => r.transpose() * p,
        }
    }
}

/// Options of [`crate::io::Ros1BagReader`] and [`crate::io::McapReader`].
#[derive(Clone, Debug)]
pub struct RosReadOptions {
    /// sensor_msgs/Imu topic; `None` finds the one topic of that type.
    pub imu_topic: Option<String>,
    /// sensor_msgs/PointCloud2 topic; `None` finds the one topic of that type.
    pub radar_topic: Option<String>,
    /// Read geometry_msgs/PoseStamped ground truth (from `ground_truth_topic`, or the one
    /// topic of that type if any).
    pub ground_truth: bool,
    pub ground_truth_topic: Option<String>,
    /// std_msgs/Header trigger topic for scan times; `None` finds the one topic of that type.
    pub trigger_topic: Option<String>,
    pub radar_stamp: StampSource,
    /// Which trigger a trigger-timed cloud belongs to.
    pub trigger_frame: TriggerFrame,
    /// Added to a trigger's stamp to time its scan, ms: the time within the radar frame the scan
    /// stands for. Half the chirp frame length times a scan at the middle of its frame.
    pub radar_frame_offset_ms: f64,
    /// sensor_msgs/FluidPressure topic (barometer); `None` reads the one topic of that type if
    /// there is exactly one, else none (no error unless a topic is named).
    pub baro_topic: Option<String>,
    /// `Trigger` is not valid here.
    pub imu_stamp: StampSource,
    /// Added to IMU header stamps (not to record times): for an IMU clocked apart from the
    /// recorder, e.g. -0.012 s.
    pub imu_time_offset_ns: i64,
    pub fields: FieldNames,
    pub radar_frame: RadarFrame,
    /// For a driver whose Doppler is positive for approaching points.
    pub negate_doppler: bool,
    pub reorder_window_ns: i64,
    /// A calibration.toml to return as the extrinsics (containers do not carry one).
    pub calibration: Option<PathBuf>,
}

impl Default for RosReadOptions {
    fn default() -> Self {
        RosReadOptions {
            imu_topic: None,
            radar_topic: None,
            ground_truth: true,
            ground_truth_topic: None,
            trigger_topic: None,
            radar_stamp: StampSource::Auto,
            trigger_frame: TriggerFrame::Auto,
            radar_frame_offset_ms: 0.0,
            baro_topic: None,
            imu_stamp: StampSource::Auto,
            imu_time_offset_ns: 0,
            fields: FieldNames::default(),
            radar_frame: RadarFrame::default(),
            negate_doppler: false,
            reorder_window_ns: DEFAULT_REORDER_WINDOW_NS,
            calibration: None,
        }
    }
}

/// Options of the ROS 1 bag and MCAP writers.
#[derive(Clone, Debug)]
pub struct RosWriteOptions {
    pub imu_topic: String,
    pub radar_topic: String,
    pub ground_truth_topic: String,
    /// Barometer records are written as sensor_msgs/FluidPressure here.
    pub baro_topic: String,
    /// When set, each scan is preceded by a std_msgs/Header on this topic stamped with the
    /// scan time (as a trigger).
    pub trigger_topic: Option<String>,
    pub cloud_layout: CloudLayout,
    /// Write cloud header stamps as 0 and frame_id empty, like the TI driver.
    pub zero_cloud_stamps: bool,
    /// Points are written in this frame.
    pub radar_frame: RadarFrame,
    pub imu_frame_id: String,
    pub radar_frame_id: String,
    pub world_frame_id: String,
    pub baro_frame_id: String,
}

impl Default for RosWriteOptions {
    fn default() -> Self {
        RosWriteOptions {
            imu_topic: "/imu".into(),
            radar_topic: "/radar/points".into(),
            ground_truth_topic: "/ground_truth/pose".into(),
            baro_topic: "/baro".into(),
            trigger_topic: None,
            cloud_layout: CloudLayout::TiMmwave,
            zero_cloud_stamps: false,
            radar_frame: RadarFrame::default(),
            imu_frame_id: "imu".into(),
            radar_frame_id: "radar".into(),
            world_frame_id: "world".into(),
            baro_frame_id: "baro".into(),
        }
    }
}
