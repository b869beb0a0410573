//! The messages `rio` sends (ODOMETRY and HEARTBEAT from the bridge, COMMAND_LONG from
//! `rio live` to ask for the IMU stream), laid out as pymavlink 2.4.50's common.xml / minimal.xml
//! define them (fields in wire order: sorted by type size, largest first, stable; extension
//! fields last in declaration order). The ids, CRC_EXTRA bytes and enum values below are
//! copied from pymavlink's generated dialect (`pymavlink.dialects.v20.common`).

use super::framing::MavMessage;

/// MAV_FRAME_LOCAL_NED: x North, y East, z Down, origin fixed to the earth.
pub const MAV_FRAME_LOCAL_NED: u8 = 1;
/// MAV_FRAME_BODY_FRD: x Forward, y Right, z Down, moving with the vehicle.
pub const MAV_FRAME_BODY_FRD: u8 = 12;
/// MAV_FRAME_LOCAL_FRD: x Forward, y Right, z Down, origin fixed to the earth, heading arbitrary.
pub const MAV_FRAME_LOCAL_FRD: u8 = 20;
/// MAV_ESTIMATOR_TYPE_VIO: visual-inertial (the closest type to radar-inertial).
pub const MAV_ESTIMATOR_TYPE_VIO: u8 = 3;
/// MAV_TYPE_ONBOARD_CONTROLLER.
pub const MAV_TYPE_ONBOARD_CONTROLLER: u8 = 18;
/// MAV_AUTOPILOT_INVALID: this component is not a flight controller.
pub const MAV_AUTOPILOT_INVALID: u8 = 8;
/// MAV_STATE_ACTIVE.
pub const MAV_STATE_ACTIVE: u8 = 4;
/// MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY.
pub const MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY: u8 = 197;
/// The MAVLink protocol version HEARTBEAT reports.
pub const MAVLINK_VERSION: u8 = 3;

/// ODOMETRY (#331).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odometry {
    /// Timestamp, µs (Unix epoch or since boot; the receiver tells them apart by magnitude).
    pub time_usec: u64,
    /// Frame of the pose (MAV_FRAME).
    pub frame_id: u8,
    /// Frame of the velocity and angular rates (MAV_FRAME).
    pub child_frame_id: u8,
    /// Position, m, in `frame_id`.
    pub position: [f32; 3],
    /// Orientation of the body in `frame_id`, w x y z (Hamilton; 1 0 0 0 is no rotation).
    pub q: [f32; 4],
    /// Linear velocity, m/s, in `child_frame_id`.
    pub velocity: [f32; 3],
    /// Roll, pitch and yaw rates, rad/s.
    pub angular_rate: [f32; 3],
    /// Upper triangle (row-major) of the 6×6 covariance of x, y, z, roll, pitch, yaw;
    /// NaN in the first element means unknown.
    pub pose_covariance: [f32; 21],
    /// Upper triangle of the 6×6 covariance of vx, vy, vz, rollspeed, pitchspeed, yawspeed.
    pub velocity_covariance: [f32; 21],
    /// Incremented when the estimate jumps (resets).
    pub reset_counter: u8,
    /// MAV_ESTIMATOR_TYPE.
    pub estimator_type: u8,
    /// Percent: -1 failed, 0 unknown, 1 worst .. 100 best.
    pub quality: i8,
}

impl MavMessage for Odometry {
    const ID: u32 = 331;
    const CRC_EXTRA: u8 = 91;
    fn payload(&self) -> Vec<u8> {
        let mut p = Vec::with_capacity(233);
        p.extend_from_slice(&self.time_usec.to_le_bytes());
        let floats = self
            .position
            .iter()
            .chain(&self.q)
            .chain(&self.velocity)
            .chain(&self.angular_rate)
            .chain(&self.pose_covariance)
            .chain(&self.velocity_covariance);
        for f in floats {
            p.extend_from_slice(&f.to_le_bytes());
        }
        p.extend_from_slice(&[
            self.frame_id,
            self.child_frame_id,
            self.reset_counter,
            self.estimator_type,
            self.quality as u8,
        ]);
        p
    }
}

/// HEARTBEAT (#0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heartbeat {
    pub mav_type: u8,
    pub autopilot: u8,
    pub base_mode: u8,
    pub custom_mode: u32,
    pub system_status: u8,
}

impl Heartbeat {
    /// The bridge's heartbeat: an active onboard controller that is not an autopilot.
    pub fn onboard_controller() -> Self {
        Heartbeat {
            mav_type: MAV_TYPE_ONBOARD_CONTROLLER,
            autopilot: MAV_AUTOPILOT_INVALID,
            base_mode: 0,
            custom_mode: 0,
            system_status: MAV_STATE_ACTIVE,
        }
    }
}

impl MavMessage for Heartbeat {
    const ID: u32 = 0;
    const CRC_EXTRA: u8 = 50;
    fn payload(&self) -> Vec<u8> {
        let mut p = Vec::with_capacity(9);
        p.extend_from_slice(&self.custom_mode.to_le_bytes());
        p.extend_from_slice(&[self.mav_type, self.autopilot, self.base_mode, self.system_status, MAVLINK_VERSION]);
        p
    }
}

/// MAV_CMD_SET_MESSAGE_INTERVAL: param1 the message id, param2 the interval in µs.
pub const MAV_CMD_SET_MESSAGE_INTERVAL: u16 = 511;

/// COMMAND_LONG (#76).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandLong {
    pub target_system: u8,
    pub target_component: u8,
    pub command: u16,
    pub confirmation: u8,
    pub params: [f32; 7],
}

impl CommandLong {
    /// Asks `target` to stream message `message_id` every `interval_us`.
    pub fn set_message_interval(target_system: u8, target_component: u8, message_id: u32, interval_us: f32) -> Self {
        let mut params = [0.0; 7];
        params[0] = message_id as f32;
        params[1] = interval_us;
        CommandLong { target_system, target_component, command: MAV_CMD_SET_MESSAGE_INTERVAL, confirmation: 0, params }
    }
}

impl MavMessage for CommandLong {
    const ID: u32 = 76;
    const CRC_EXTRA: u8 = 152;
    fn payload(&self) -> Vec<u8> {
        let mut p = Vec::with_capacity(33);
        for v in self.params {
            p.extend_from_slice(&v.to_le_bytes());
        }
        p.extend_from_slice(&self.command.to_le_bytes());
        p.extend_from_slice(&[self.target_system, self.target_component, self.confirmation]);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::framing::Framer;

    #[test]
    fn set_message_interval_matches_pymavlink_bytes() {
        // pymavlink 2.4.50: command_long_encode(1, 1, 511, 0, 105, 5000, 0, 0, 0, 0, 0), seq 0.
        let reference = [
            253, 32, 0, 0, 0, 1, 1, 76, 0, 0, 0, 0, 210, 66, 0, 64, 156, 69, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
            0, 0, 0, 0, 0, 0, 255, 1, 1, 1, 244, 44,
        ];
        let mut framer = Framer::new(1, 1);
        assert_eq!(framer.frame(&CommandLong::set_message_interval(1, 1, 105, 5000.0)), reference.to_vec());
    }

    /// The ODOMETRY of the reference packets below.
    fn reference_odometry() -> Odometry {
        let mut pose_covariance = [0.0f32; 21];
        pose_covariance[0] = 0.25;
        pose_covariance[6] = 0.5;
        pose_covariance[11] = 1.0;
        pose_covariance[20] = f32::NAN;
        let mut velocity_covariance = [f32::NAN; 21];
        velocity_covariance[0] = 0.125;
        Odometry {
            time_usec: 1_234_567_890_123,
            frame_id: MAV_FRAME_LOCAL_FRD,
            child_frame_id: MAV_FRAME_BODY_FRD,
            position: [1.5, -2.25, 3.0],
            q: [0.5, -0.5, 0.5, -0.5],
            velocity: [0.75, -1.0, 2.0],
            angular_rate: [0.0625, -0.125, 0.25],
            pose_covariance,
            velocity_covariance,
            reset_counter: 2,
            estimator_type: MAV_ESTIMATOR_TYPE_VIO,
            quality: 77,
        }
    }

    /// Encoded by pymavlink 2.4.50 (`MAVLink(None, srcSystem=1, srcComponent=197)`, seq 5):
    /// the same field values as `reference_odometry`, NaN as Python's float('nan').
    const ODOMETRY_PYMAVLINK: &str = include_str!("../testdata/odometry_pymavlink.hex");
    /// A HEARTBEAT from pymavlink (type 18, autopilot 8, base_mode 0, custom_mode 0,
    /// system_status 4, seq 6, system 1, component 197).
    const HEARTBEAT_PYMAVLINK: &str = include_str!("../testdata/heartbeat_pymavlink.hex");

    fn unhex(s: &str) -> Vec<u8> {
        let s: String = s.split_whitespace().collect();
        (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex test data")).collect()
    }

    #[test]
    fn odometry_payload_has_the_wire_size() {
        assert_eq!(reference_odometry().payload().len(), 8 + 4 * 55 + 5);
    }

    #[test]
    fn odometry_matches_pymavlink_bytes() {
        let mut f = Framer::new(1, MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY);
        for _ in 0..5 {
            f.frame(&Heartbeat::onboard_controller());
        }
        assert_eq!(f.frame(&reference_odometry()), unhex(ODOMETRY_PYMAVLINK));
        assert_eq!(f.frame(&Heartbeat::onboard_controller()), unhex(HEARTBEAT_PYMAVLINK));
    }

    #[test]
    fn a_changed_field_changes_the_crc() {
        // The reference bytes would still match if the CRC were not checked: make sure one
        // flipped field gives a different packet.
        let mut f = Framer::new(1, MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY);
        let mut o = reference_odometry();
        o.quality = 78;
        let mut f2 = f.clone();
        let a = f.frame(&o);
        let b = f2.frame(&reference_odometry());
        assert_ne!(a[a.len() - 2..], b[b.len() - 2..]);
    }
}
