//! Timing point clouds by a trigger topic (std_msgs/Header, one per radar frame): which trigger
//! a cloud belongs to, and where in the frame after it the scan is placed.
//!
//! The ti_mmwave_rospkg driver's UART reader hands a frame's bytes to its parser only when it
//! sees the next frame's magic word (a ping-pong buffer), so the cloud published after trigger k
//! is frame k-1's: `TriggerFrame::Previous`. docs/data.md has the measurement.

use super::options::TriggerFrame;
use crate::io::error::ReadErrorKind;
use crate::io::report::{ReadReport, Warning};
use eskf::Time;

/// The trigger history and the frame choice of one radar topic.
#[derive(Clone, Debug)]
pub struct TriggerClock {
    requested: TriggerFrame,
    /// `Latest` or `Previous` once the first cloud has been seen.
    resolved: Option<TriggerFrame>,
    offset_ns: i64,
    latest: Option<Time>,
    previous: Option<Time>,
    /// A trigger arrived since the last cloud.
    fresh: bool,
}

impl TriggerClock {
    pub fn new(frame: TriggerFrame, offset_ms: f64) -> Result<Self, ReadErrorKind> {
        if !(offset_ms.is_finite() && offset_ms.abs() <= 1000.0) {
            return Err(ReadErrorKind::Invalid(format!(
                "the radar frame offset must be within +-1000 ms, got {offset_ms} ms"
            )));
        }
        let resolved = (frame != TriggerFrame::Auto).then_some(frame);
        let offset_ns = (offset_ms * 1e6).round() as i64;
        Ok(TriggerClock { requested: frame, resolved, offset_ns, latest: None, previous: None, fresh: false })
    }

    /// A trigger message with its stamp (its record time where the stamp is zero).
    pub fn on_trigger(&mut self, stamp: Time) {
        self.previous = self.latest.replace(stamp);
        self.fresh = true;
    }

    /// The frame in use; decided by the first cloud under `Auto`: `Previous` when its header
    /// stamp is zero (we are here because the timing comes from the trigger topic).
    fn frame(&mut self, stamp_is_zero: bool, topic: &str, report: &mut ReadReport) -> TriggerFrame {
        if let Some(f) = self.resolved {
            return f;
        }
        let (frame, reason) = if stamp_is_zero {
            (
                TriggerFrame::Previous,
                "the clouds' header stamps are zero and the trigger topic times them (the ti_mmwave_rospkg \
                 signature: its UART reader hands a frame to the parser when the next frame begins, so the \
                 cloud after trigger k is frame k-1's)",
            )
        } else {
            (TriggerFrame::Latest, "the clouds' header stamps are set (not the ti_mmwave_rospkg signature)")
        };
        debug_assert_eq!(self.requested, TriggerFrame::Auto);
        report.warn(Warning::TriggerFrameChosen {
            topic: topic.into(),
            frame: format!("{frame:?}"),
            reason: reason.into(),
        });
        self.resolved = Some(frame);
        frame
    }

    /// The time of a cloud received at `record_time` with header stamp `stamp`: its trigger's
    /// stamp plus the frame offset. With no new trigger since the last cloud, the record time
    /// (warned); `None` when its frame's trigger is not in the recording (skip the cloud).
    pub fn scan_time(&mut self, stamp: Time, record_time: Time, topic: &str, report: &mut ReadReport) -> Option<Time> {
        let frame = self.frame(stamp == Time::ZERO, topic, report);
        if !std::mem::take(&mut self.fresh) {
            report.warn(Warning::MissingTrigger { topic: topic.into(), time: record_time });
            return Some(record_time);
        }
        let trigger = match frame {
            TriggerFrame::Previous => self.previous,
            _ => self.latest,
        };
        match trigger {
            Some(t) => Some(Time(t.0 + self.offset_ns)),
            None => {
                report.scans_without_trigger += 1;
                report.warn(Warning::Note(format!(
                    "{topic}: the cloud at t={record_time} belongs to the trigger before the first one recorded: skipped"
                )));
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: i64 = 1_000_000;

    fn clock(frame: TriggerFrame, offset_ms: f64) -> TriggerClock {
        TriggerClock::new(frame, offset_ms).unwrap()
    }

    #[test]
    fn latest_takes_the_trigger_just_before_the_cloud() {
        let (mut c, mut r) = (clock(TriggerFrame::Latest, 0.0), ReadReport::default());
        c.on_trigger(Time(100 * MS));
        assert_eq!(c.scan_time(Time::ZERO, Time(128 * MS), "/r", &mut r), Some(Time(100 * MS)));
        c.on_trigger(Time(198 * MS));
        assert_eq!(c.scan_time(Time::ZERO, Time(225 * MS), "/r", &mut r), Some(Time(198 * MS)));
        assert!(r.warnings.is_empty());
    }

    #[test]
    fn previous_takes_the_trigger_before_and_skips_the_first_cloud() {
        let (mut c, mut r) = (clock(TriggerFrame::Previous, 9.25), ReadReport::default());
        c.on_trigger(Time(100 * MS));
        assert_eq!(c.scan_time(Time::ZERO, Time(128 * MS), "/r", &mut r), None);
        assert_eq!(r.scans_without_trigger, 1);
        c.on_trigger(Time(198 * MS));
        assert_eq!(c.scan_time(Time::ZERO, Time(225 * MS), "/r", &mut r), Some(Time(100 * MS + 9_250_000)));
    }

    #[test]
    fn auto_is_previous_for_zero_stamps_and_latest_otherwise() {
        for (stamp, expected) in [(Time::ZERO, TriggerFrame::Previous), (Time(5), TriggerFrame::Latest)] {
            let (mut c, mut r) = (clock(TriggerFrame::Auto, 0.0), ReadReport::default());
            c.on_trigger(Time(100 * MS));
            c.on_trigger(Time(200 * MS));
            let t = c.scan_time(stamp, Time(228 * MS), "/r", &mut r).unwrap();
            let want = if expected == TriggerFrame::Previous { Time(100 * MS) } else { Time(200 * MS) };
            assert_eq!(t, want);
            let chosen = r.warnings.iter().find_map(|w| match w {
                Warning::TriggerFrameChosen { frame, .. } => Some(frame.clone()),
                _ => None,
            });
            assert_eq!(chosen, Some(format!("{expected:?}")));
        }
    }

    #[test]
    fn a_cloud_without_a_new_trigger_takes_its_record_time() {
        let (mut c, mut r) = (clock(TriggerFrame::Latest, 0.0), ReadReport::default());
        c.on_trigger(Time(100 * MS));
        c.scan_time(Time::ZERO, Time(128 * MS), "/r", &mut r);
        assert_eq!(c.scan_time(Time::ZERO, Time(160 * MS), "/r", &mut r), Some(Time(160 * MS)));
        assert!(matches!(r.warnings[0], Warning::MissingTrigger { .. }));
    }

    #[test]
    fn a_bad_offset_is_an_error() {
        assert!(TriggerClock::new(TriggerFrame::Auto, f64::NAN).is_err());
        assert!(TriggerClock::new(TriggerFrame::Auto, 5000.0).is_err());
    }
}
