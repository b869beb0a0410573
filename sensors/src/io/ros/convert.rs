//! Between ROS messages and [`Record`]s: topic selection, stamp sources, frame conventions.

use super::msgs::{self, FluidPressureMsg, Header, ImuMsg, MsgKind, PoseStampedMsg};
use super::options::{RosReadOptions, RosWriteOptions, StampSource, TriggerFrame};
use super::trigger::TriggerClock;
use super::wire::{Decoder, Dialect, Encoder};
use crate::data::{BaroSample, ImuSample, RadarScan, Record, StampedPose};
use crate::io::error::ReadErrorKind;
use crate::io::fields::unit_quaternion;
use crate::io::pointcloud2::build_cloud;
use crate::io::report::{ReadReport, Warning};
use eskf::Time;
use nalgebra::Vector3;

/// What a topic is read as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Imu,
    Radar,
    GroundTruth,
    Trigger,
    Baro,
}

/// The topics of a file: (topic, type name), one entry per distinct pair.
pub type TopicList = Vec<(String, String)>;

fn list(topics: &TopicList) -> String {
    if topics.is_empty() {
        return "none".into();
    }
    topics.iter().map(|(t, ty)| format!("{t} [{ty}]")).collect::<Vec<_>>().join(", ")
}

/// Picks the topic for `kind`: the named one (checked), or the single one of that type.
fn select(
    topics: &TopicList,
    kind: MsgKind,
    named: Option<&str>,
    required: bool,
    option: &str,
) -> Result<Option<String>, ReadErrorKind> {
    if let Some(name) = named {
        let found: Vec<&(String, String)> = topics.iter().filter(|(t, _)| t == name).collect();
        if found.is_empty() {
            return Err(ReadErrorKind::TopicSelection(format!(
                "topic `{name}` is not in the file; topics: {}",
                list(topics)
            )));
        }
        if let Some((_, ty)) = found.iter().find(|(_, ty)| MsgKind::from_type_name(ty) != Some(kind)) {
            return Err(ReadErrorKind::WrongType {
                topic: name.into(),
                expected: kind.ros1_name().into(),
                found: ty.clone(),
            });
        }
        return Ok(Some(name.into()));
    }
    let mut cands: Vec<&String> =
        topics.iter().filter(|(_, ty)| MsgKind::from_type_name(ty) == Some(kind)).map(|(t, _)| t).collect();
    cands.dedup();
    match cands.len() {
        1 => Ok(Some(cands[0].clone())),
        0 if !required => Ok(None),
        0 => Err(ReadErrorKind::TopicSelection(format!("no {} topic; topics: {}", kind.ros1_name(), list(topics)))),
        _ => Err(ReadErrorKind::TopicSelection(format!(
            "several {} topics ({}); choose one with the `{option}` option",
            kind.ros1_name(),
            cands.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// The barometer topic: the named one (checked), else the single FluidPressure topic if there
/// is exactly one. Several unnamed ones are not an error (the barometer is optional): none is
/// read, and the note says so.
fn select_baro(topics: &TopicList, named: Option<&str>) -> Result<(Option<String>, Option<Warning>), ReadErrorKind> {
    if named.is_some() {
        return Ok((select(topics, MsgKind::FluidPressure, named, true, "baro_topic")?, None));
    }
    let kind = Some(MsgKind::FluidPressure);
    let mut cands: Vec<&str> =
        topics.iter().filter(|(_, ty)| MsgKind::from_type_name(ty) == kind).map(|(t, _)| t.as_str()).collect();
    cands.dedup();
    Ok(match cands.as_slice() {
        [one] => (Some(one.to_string()), None),
        [] => (None, None),
        several => {
            let note = format!(
                "several sensor_msgs/FluidPressure topics ({}): no barometer is read; choose one with the `baro_topic` option",
                several.join(", ")
            );
            (None, Some(Warning::Note(note)))
        }
    })
}

/// How much further back than the reorder window a scan timed by the previous trigger may lie:
/// 0.5 s, one frame period of a radar running at 2 Hz or faster.
pub const PREVIOUS_TRIGGER_SLACK_NS: i64 = 500_000_000;

/// Turns decoded messages into records according to the options.
pub struct RosConverter {
    opts: RosReadOptions,
    pub imu_topic: String,
    pub radar_topic: String,
    pub ground_truth_topic: Option<String>,
    pub trigger_topic: Option<String>,
    pub baro_topic: Option<String>,
    radar_stamp: Option<StampSource>,
    imu_stamp: Option<StampSource>,
    trigger: TriggerClock,
    /// Warnings of the topic selection, reported with the first message.
    notes: Vec<Warning>,
}

impl RosConverter {
    pub fn new(topics: &TopicList, opts: &RosReadOptions) -> Result<Self, ReadErrorKind> {
        if opts.imu_stamp == StampSource::Trigger {
            return Err(ReadErrorKind::Invalid("the IMU stamp source cannot be a trigger topic".into()));
        }
        let imu = select(topics, MsgKind::Imu, opts.imu_topic.as_deref(), true, "imu_topic")?.unwrap_or_default();
        let radar =
            select(topics, MsgKind::PointCloud2, opts.radar_topic.as_deref(), true, "radar_topic")?.unwrap_or_default();
        let gt = if opts.ground_truth {
            select(topics, MsgKind::PoseStamped, opts.ground_truth_topic.as_deref(), false, "ground_truth_topic")?
        } else {
            None
        };
        let wants_trigger = matches!(opts.radar_stamp, StampSource::Trigger | StampSource::Auto);
        let trigger = if wants_trigger {
            let required = opts.radar_stamp == StampSource::Trigger;
            select(topics, MsgKind::Header, opts.trigger_topic.as_deref(), required, "trigger_topic")?
        } else {
            None
        };
        let (baro, note) = select_baro(topics, opts.baro_topic.as_deref())?;
        let fixed = |s: &StampSource| (*s != StampSource::Auto).then(|| s.clone());
        Ok(RosConverter {
            radar_stamp: fixed(&opts.radar_stamp),
            imu_stamp: fixed(&opts.imu_stamp),
            trigger: TriggerClock::new(opts.trigger_frame, opts.radar_frame_offset_ms)?,
            opts: opts.clone(),
            imu_topic: imu,
            radar_topic: radar,
            ground_truth_topic: gt,
            trigger_topic: trigger,
            baro_topic: baro,
            notes: note.into_iter().collect(),
        })
    }

    /// The reorder window the readers use: the option's, widened by [`PREVIOUS_TRIGGER_SLACK_NS`]
    /// where clouds may be timed by the previous trigger, since such a scan lies a whole radar
    /// frame period (plus the driver's delay) before the messages that arrive with it.
    pub fn reorder_window_ns(&self) -> i64 {
        let o = &self.opts;
        let previous = self.trigger_topic.is_some()
            && o.trigger_frame != TriggerFrame::Latest
            && matches!(o.radar_stamp, StampSource::Auto | StampSource::Trigger);
        let offset_ns = (o.radar_frame_offset_ms.abs() * 1e6).round() as i64;
        o.reorder_window_ns.saturating_add(if previous { PREVIOUS_TRIGGER_SLACK_NS + offset_ns } else { 0 })
    }

    pub fn role(&self, topic: &str) -> Option<Role> {
        if topic == self.imu_topic {
            Some(Role::Imu)
        } else if topic == self.radar_topic {
            Some(Role::Radar)
        } else if self.ground_truth_topic.as_deref() == Some(topic) {
            Some(Role::GroundTruth)
        } else if self.trigger_topic.as_deref() == Some(topic) {
            Some(Role::Trigger)
        } else if self.baro_topic.as_deref() == Some(topic) {
            Some(Role::Baro)
        } else {
            None
        }
    }

    /// The stamp source of the radar's (or the IMU's) messages: the configured one, or the
    /// one [`Self::choose`] picks from the first message's `stamp` and keeps.
    fn stamp_source(&mut self, radar: bool, stamp: Time, report: &mut ReadReport) -> StampSource {
        let known = if radar { &self.radar_stamp } else { &self.imu_stamp };
        if let Some(s) = known {
            return s.clone();
        }
        let topic = if radar { &self.radar_topic } else { &self.imu_topic };
        let chosen = self.choose(topic, stamp, radar, report);
        *(if radar { &mut self.radar_stamp } else { &mut self.imu_stamp }) = Some(chosen.clone());
        chosen
    }

    fn choose(&self, topic: &str, stamp: Time, radar: bool, report: &mut ReadReport) -> StampSource {
        let (source, reason) = if stamp != Time::ZERO {
            (StampSource::Header, "header stamps are set")
        } else if radar && self.trigger_topic.is_some() {
            (StampSource::Trigger, "header stamps are zero and there is a trigger topic")
        } else {
            (StampSource::RecordTime, "header stamps are zero")
        };
        if source != StampSource::Header {
            report.warn(Warning::StampSourceChosen {
                topic: topic.into(),
                source: format!("{source:?}"),
                reason: reason.into(),
            });
        }
        source
    }

    fn stamp_or_err(stamp: Time, what: &str) -> Result<Time, ReadErrorKind> {
        if stamp == Time::ZERO {
            Err(ReadErrorKind::BadMessage(format!(
                "{what} header stamp is zero; choose the record-time or trigger stamp source"
            )))
        } else {
            Ok(stamp)
        }
    }

    /// Decodes one message of a topic with a role; `None` for trigger messages and skipped clouds.
    pub fn convert(
        &mut self,
        role: Role,
        record_time: Time,
        mut d: Decoder,
        report: &mut ReadReport,
    ) -> Result<Option<Record>, ReadErrorKind> {
        self.notes.drain(..).for_each(|w| report.warn(w));
        match role {
            Role::Imu => self.imu(record_time, &mut d, report).map(Some),
            Role::Radar => self.radar(record_time, &mut d, report),
            Role::GroundTruth => Self::pose(record_time, &mut d).map(Some),
            Role::Baro => Self::baro(record_time, &mut d).map(Some),
            Role::Trigger => {
                let h = msgs::decode_header(&mut d)?;
                self.trigger.on_trigger(if h.stamp == Time::ZERO { record_time } else { h.stamp });
                Ok(None)
            }
        }
    }

    fn imu(&mut self, record_time: Time, d: &mut Decoder, report: &mut ReadReport) -> Result<Record, ReadErrorKind> {
        let m = msgs::decode_imu(d)?;
        let src = self.stamp_source(false, m.header.stamp, report);
        let t = match src {
            StampSource::RecordTime => record_time,
            _ => Time(Self::stamp_or_err(m.header.stamp, "IMU")?.0 + self.opts.imu_time_offset_ns),
        };
        let v = m.angular_velocity.iter().chain(m.linear_acceleration.iter());
        if let Some(x) = v.clone().find(|x| !x.is_finite()) {
            return Err(ReadErrorKind::NonFinite { column: "sensor_msgs/Imu".into(), value: x.to_string() });
        }
        let [wx, wy, wz] = m.angular_velocity;
        let [ax, ay, az] = m.linear_acceleration;
        Ok(Record::Imu(ImuSample { t, accel: Vector3::new(ax, ay, az), gyro: Vector3::new(wx, wy, wz) }))
    }

    fn radar(
        &mut self,
        record_time: Time,
        d: &mut Decoder,
        report: &mut ReadReport,
    ) -> Result<Option<Record>, ReadErrorKind> {
        let c = msgs::decode_pointcloud2(d)?;
        let src = self.stamp_source(true, c.header.stamp, report);
        let t = match src {
            StampSource::RecordTime => record_time,
            StampSource::Trigger => {
                match self.trigger.scan_time(c.header.stamp, record_time, &self.radar_topic, report) {
                    Some(t) => {
                        report.scans_trigger_timed += 1;
                        t
                    }
                    None => return Ok(None),
                }
            }
            _ => Self::stamp_or_err(c.header.stamp, "point cloud")?,
        };
        let mut dec = c.radar_points(&self.opts.fields)?;
        if dec.non_finite_skipped > 0 {
            report.non_finite_points_skipped += dec.non_finite_skipped as u64;
            report.warn(Warning::NonFinitePointsSkipped { time: t, count: dec.non_finite_skipped });
        }
        for p in &mut dec.points {
            p.position = self.opts.radar_frame.to_ours(p.position);
            if self.opts.negate_doppler {
                p.doppler = -p.doppler;
            }
        }
        Ok(Some(Record::Radar(RadarScan { t, points: dec.points })))
    }

    fn pose(record_time: Time, d: &mut Decoder) -> Result<Record, ReadErrorKind> {
        let m = msgs::decode_pose_stamped(d)?;
        if let Some(x) = m.position.iter().chain(m.orientation.iter()).find(|x| !x.is_finite()) {
            return Err(ReadErrorKind::NonFinite { column: "geometry_msgs/PoseStamped".into(), value: x.to_string() });
        }
        let t = if m.header.stamp == Time::ZERO { record_time } else { m.header.stamp };
        let [x, y, z] = m.position;
        Ok(Record::GroundTruth(StampedPose {
            t,
            position: Vector3::new(x, y, z),
            orientation: unit_quaternion(m.orientation)?,
        }))
    }

    /// A barometer reading, at its header stamp (the record time where that is zero).
    fn baro(record_time: Time, d: &mut Decoder) -> Result<Record, ReadErrorKind> {
        let m = msgs::decode_fluid_pressure(d)?;
        let column = "sensor_msgs/FluidPressure.fluid_pressure";
        let p = m.fluid_pressure;
        if !p.is_finite() {
            return Err(ReadErrorKind::NonFinite { column: column.into(), value: p.to_string() });
        }
        if p <= 0.0 {
            return Err(ReadErrorKind::NonPositive { column: column.into(), value: p });
        }
        let t = if m.header.stamp == Time::ZERO { record_time } else { m.header.stamp };
        Ok(Record::Baro(BaroSample { t, pressure_pa: p }))
    }
}

/// One message to write: topic, type, record time and serialized payload.
pub struct OutMessage {
    pub topic: String,
    pub kind: MsgKind,
    pub time: Time,
    pub data: Vec<u8>,
}

/// Encodes records as messages (the writers' shared front half).
pub struct RosEncoder {
    pub opts: RosWriteOptions,
    dialect: Dialect,
    seq: [u32; 5],
}

impl RosEncoder {
    pub fn new(opts: &RosWriteOptions, dialect: Dialect) -> Self {
        RosEncoder { opts: opts.clone(), dialect, seq: [0; 5] }
    }

    fn header(&mut self, i: usize, stamp: Time, frame_id: &str) -> Header {
        self.seq[i] += 1;
        Header { seq: self.seq[i], stamp, frame_id: frame_id.into() }
    }

    /// The topics and types this encoder writes, for declaring connections up front.
    pub fn topics(&self) -> Vec<(String, MsgKind)> {
        let o = &self.opts;
        let mut v = vec![
            (o.imu_topic.clone(), MsgKind::Imu),
            (o.radar_topic.clone(), MsgKind::PointCloud2),
            (o.ground_truth_topic.clone(), MsgKind::PoseStamped),
            (o.baro_topic.clone(), MsgKind::FluidPressure),
        ];
        if let Some(t) = &o.trigger_topic {
            v.push((t.clone(), MsgKind::Header));
        }
        v
    }

    pub fn encode(&mut self, r: &Record) -> Vec<OutMessage> {
        let mut e = Encoder::new(self.dialect);
        let mut out = Vec::new();
        match r {
            Record::Imu(s) => {
                let header = self.header(0, s.t, &self.opts.imu_frame_id.clone());
                let m = ImuMsg {
                    header,
                    orientation: [0.0, 0.0, 0.0, 1.0],
                    angular_velocity: s.gyro.into(),
                    linear_acceleration: s.accel.into(),
                };
                msgs::encode_imu(&mut e, &m);
                out.push(OutMessage { topic: self.opts.imu_topic.clone(), kind: MsgKind::Imu, time: s.t, data: e.buf });
            }
            Record::Radar(scan) => {
                if let Some(tt) = self.opts.trigger_topic.clone() {
                    let h = self.header(3, scan.t, &self.opts.radar_frame_id.clone());
                    let mut te = Encoder::new(self.dialect);
                    msgs::encode_header(&mut te, &h);
                    out.push(OutMessage { topic: tt, kind: MsgKind::Header, time: scan.t, data: te.buf });
                }
                let mut header = self.header(1, scan.t, &self.opts.radar_frame_id.clone());
                if self.opts.zero_cloud_stamps {
                    header.stamp = Time::ZERO;
                    header.frame_id.clear();
                }
                let pts: Vec<_> = scan
                    .points
                    .iter()
                    .map(|p| {
                        let mut q = *p;
                        q.position = self.opts.radar_frame.from_ours(p.position);
                        q
                    })
                    .collect();
                let cloud = build_cloud(header, &pts, self.opts.cloud_layout);
                msgs::encode_pointcloud2(&mut e, &cloud);
                out.push(OutMessage {
                    topic: self.opts.radar_topic.clone(),
                    kind: MsgKind::PointCloud2,
                    time: scan.t,
                    data: e.buf,
                });
            }
            Record::GroundTruth(p) => {
                let header = self.header(2, p.t, &self.opts.world_frame_id.clone());
                let q = p.orientation.as_ref();
                let m = PoseStampedMsg { header, position: p.position.into(), orientation: [q.i, q.j, q.k, q.w] };
                msgs::encode_pose_stamped(&mut e, &m);
                out.push(OutMessage {
                    topic: self.opts.ground_truth_topic.clone(),
                    kind: MsgKind::PoseStamped,
                    time: p.t,
                    data: e.buf,
                });
            }
            Record::Baro(b) => {
                let header = self.header(4, b.t, &self.opts.baro_frame_id.clone());
                // Variance 0: "unknown" (sensor_msgs/FluidPressure).
                let m = FluidPressureMsg { header, fluid_pressure: b.pressure_pa, variance: 0.0 };
                msgs::encode_fluid_pressure(&mut e, &m);
                let topic = self.opts.baro_topic.clone();
                out.push(OutMessage { topic, kind: MsgKind::FluidPressure, time: b.t, data: e.buf });
            }
        }
        out
    }
}
