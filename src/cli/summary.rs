//! The summary table printed at the end of a run (and saved as summary.txt).

use rio::config::RadarNoiseConfig;
use rio::estimator::StageReport;
use rio_batch::run::{position_errors, RunOutput};
use rio_eval::Spread;
use sensors::{Extrinsics, StampedPose};
use std::fmt::Write;

/// What the summary is about, besides the run itself.
pub struct SummaryInput<'a> {
    /// First words of the header line, e.g. "simulated mission (seed 1)" or "flight.bag".
    pub source: String,
    pub duration_s: f64,
    pub scans: usize,
    pub imu_samples: usize,
    /// Ground truth, empty if the recording has none.
    pub truth: &'a [StampedPose],
    /// The true extrinsics, where known (simulations).
    pub true_extrinsics: Option<Extrinsics>,
    /// The extrinsics the run started from.
    pub initial_extrinsics: Extrinsics,
    /// How the records were obtained ("simulation" or "reading") and how long it took, s.
    pub prepare: (&'static str, f64),
    /// Warnings of the reader (Debug form), if any.
    pub read_warnings: Vec<String>,
    /// Why the radar time offset was estimated (None: it was not).
    pub time_offset: Option<&'static str>,
    /// The estimator's noise model, e.g. "defaults (RioConfig::default(), ...)".
    pub estimator_noise: String,
    /// The radar noise the estimator was configured with (beside what it learnt).
    pub radar: &'a RadarNoiseConfig,
    pub out: &'a RunOutput,
}

/// Where the recording was run again from the calibration it taught (rio_batch::rerun).
fn write_passes(t: &mut String, out: &RunOutput) -> std::fmt::Result {
    let Some(first) = out.passes.first() else { return Ok(()) };
    if !first.beyond_prior {
        return Ok(());
    }
    let d = first.departure;
    if out.passes.len() == 1 {
        // Not run again: `max_reruns` is 0, or the estimates were streamed.
        return writeln!(
            t,
            "    calibration off        the run moved it {:.3} m {:.2} deg, beyond its prior (χ² {:.1} in its σ): run again from the output's calibration.toml",
            d.translation_m, d.rotation_deg, d.in_prior
        );
    }
    writeln!(
        t,
        "    calibration runs: the first moved it beyond its prior, so the recording ran again from what it learnt"
    )?;
    for (k, pass) in out.passes.iter().enumerate() {
        let d = pass.departure;
        let label = match k + 1 == out.passes.len() {
            true => format!("run {} (this output)", k + 1),
            false => format!("run {} moved it", k + 1),
        };
        let chi2 = match k {
            0 => format!("χ² {:.1} in the prior's σ, {:.1} in its own at the end", d.in_prior, d.in_final),
            _ => format!("χ² {:.1} in its own σ at the end", d.in_final),
        };
        writeln!(t, "      {label:<22}{:>7.3} m   {:>6.2} deg   ({chi2})", d.translation_m, d.rotation_deg)?;
    }
    Ok(())
}

/// The summary as text (ending in a newline).
pub fn summary(s: &SummaryInput) -> String {
    let mut t = String::new();
    // Writing to a String cannot fail.
    let _ = write_summary(&mut t, s);
    t
}

fn write_summary(t: &mut String, s: &SummaryInput) -> std::fmt::Result {
    let out = s.out;
    let have_truth = !s.truth.is_empty();
    let distance: f64 = if have_truth {
        s.truth.windows(2).map(|w| (w[1].position - w[0].position).norm()).sum()
    } else {
        out.estimates.windows(2).map(|w| (w[1].state.p - w[0].state.p).norm()).sum()
    };
    writeln!(
        t,
        "rio: {}, {:.1} s, {:.2} m flown{}, {} scans, {} IMU samples",
        s.source,
        s.duration_s,
        distance,
        if have_truth { "" } else { " (estimated)" },
        s.scans,
        s.imu_samples
    )?;
    writeln!(t, "estimator noise: {}", s.estimator_noise)?;
    writeln!(t)?;
    writeln!(t, "  accuracy")?;
    let errors = position_errors(&out.estimates, s.truth);
    if errors.is_empty() {
        writeln!(t, "    no ground truth: accuracy not measured")?;
    } else {
        let n = errors.len() as f64;
        let mae = errors.iter().fold(nalgebra::Vector3::zeros(), |acc, (_, e)| acc + e.abs()) / n;
        let rmse = (errors.iter().map(|(_, e)| e.norm_squared()).sum::<f64>() / n).sqrt();
        let final_error = errors.last().map(|(_, e)| e.norm()).unwrap_or(f64::NAN);
        writeln!(
            t,
            "    final drift            {:>8.3} m   {:>6.2} % of distance",
            final_error,
            100.0 * final_error / distance
        )?;
        writeln!(
            t,
            "    norm of MAE (eq. 8)    {:>8.3} m   (x {:.3}, y {:.3}, z {:.3})",
            mae.norm(),
            mae.x,
            mae.y,
            mae.z
        )?;
        writeln!(t, "    ATE RMSE (no align)    {:>8.3} m", rmse)?;
    }
    let (label, reference) = match s.true_extrinsics {
        Some(truth) => ("extrinsics error      ", truth),
        None => ("extrinsics change     ", s.initial_extrinsics),
    };
    let ext_m = (out.final_extrinsics.translation - reference.translation).norm();
    let ext_deg = out.final_extrinsics.rotation.angle_to(&reference.rotation).to_degrees();
    writeln!(t, "    {label} {:>8.3} m   {:>6.2} deg", ext_m, ext_deg)?;
    if let Some((sigma_t, sigma_r)) = out.final_extrinsics_sigmas {
        // The norm of the per-axis sigmas: the RMS error a consistent filter expects.
        let (cm, deg) = (sigma_t * 100.0, sigma_r.map(f64::to_degrees));
        writeln!(t, "    extrinsics σ at the end{:>8.3} m   {:>6.2} deg", sigma_t.norm(), deg.norm())?;
        writeln!(
            t,
            "      per axis: translation (IMU x y z) {:.1} {:.1} {:.1} cm, rotation (radar x y z) {:.2} {:.2} {:.2} deg",
            cm.x, cm.y, cm.z, deg.x, deg.y, deg.z
        )?;
    }
    write_passes(t, out)?;
    if let (Some(why), Some(last)) = (s.time_offset, out.scans.last()) {
        let (offset, sigma) = (last.time_offset_s * 1e3, last.time_offset_sigma_s * 1e3);
        writeln!(t, "    radar time offset      {offset:>8.1} ms    σ {sigma:.1} ms ({why})")?;
    }

    write_learnt_noise(t, out, s.radar)?;
    write_updates(t, out)?;
    writeln!(t, "  timing (this machine; estimator work alone, reading and output not included)")?;
    writeln!(t, "    {:<22} {:>8.2} s", s.prepare.0, s.prepare.1)?;
    writeln!(
        t,
        "    estimator              {:>8.2} s   real-time factor {:.0}x{}",
        out.wall_s,
        s.duration_s / out.wall_s.max(1e-9),
        match out.passes.len() {
            0 | 1 => String::new(),
            n => format!(" ({n} runs of the recording)"),
        }
    )?;
    write_spread(t, "per radar scan", rio_batch::run::spread_of(&out.timing.radar_scan, 1e3), "ms", 3)?;
    write_spread(t, "per IMU propagation", rio_batch::run::spread_of(&out.timing.imu_propagation, 1e6), "us", 2)?;
    if !s.read_warnings.is_empty() {
        writeln!(t, "  {} reader warnings, first: {}", s.read_warnings.len(), s.read_warnings[0])?;
    }
    if !out.warnings.is_empty() {
        writeln!(t, "  {} warnings, first: {}", out.warnings.len(), out.warnings[0])?;
    }
    Ok(())
}

/// One stage's row: its accepted and rejected updates and its median wall time per call.
fn write_stage(t: &mut String, name: &str, reports: &[&StageReport]) -> std::fmt::Result {
    let (accepted, rejected) =
        reports.iter().fold((0, 0), |(a, r), s| (a + s.updates.accepted, r + s.updates.rejected));
    let mut ms: Vec<f64> = reports.iter().filter(|s| !s.skipped).map(|s| s.seconds * 1e3).collect();
    ms.sort_by(f64::total_cmp);
    let median = ms.get(ms.len() / 2).map_or(String::new(), |&m| call_time(m));
    writeln!(t, "    {name:<22} {:>8} {:<10}{median}", accepted, format!("({rejected})"))
}

/// A stage's time per call, given in ms: in µs below 0.01 ms, where three decimals of a
/// millisecond would print a barometer's or a zero-velocity test's call as 0.000.
fn call_time(ms: f64) -> String {
    if ms < 0.01 {
        format!("{:>10.2} us", ms * 1e3)
    } else {
        format!("{ms:>10.3} ms")
    }
}

/// `label  median unit (p90, p99)` of a timing, or `none` when nothing was timed.
fn write_spread(t: &mut String, label: &str, timing: Option<Spread>, unit: &str, digits: usize) -> std::fmt::Result {
    match timing {
        Some(spread) => writeln!(t, "    {label:<22} {}", spread.describe(unit, digits)),
        None => writeln!(t, "    {label:<22}     none"),
    }
}

/// The radar noise the Doppler stage learnt by the last scan, beside the configured: what a
/// user who does not know their radar's noise can put into `[radar]`.
fn write_learnt_noise(t: &mut String, out: &RunOutput, radar: &RadarNoiseConfig) -> std::fmt::Result {
    let last = |key| out.scans.iter().rev().find_map(|s| s.value(key));
    let (Some(sigma), Some(scale)) = (last("learnt_doppler_sigma"), last("learnt_angle_scale")) else {
        return Ok(());
    };
    writeln!(t, "  radar noise learnt from the scans (configured)")?;
    writeln!(t, "    Doppler sigma          {sigma:>8.3} m/s ({:.3})", radar.doppler_sigma_m_s)?;
    writeln!(
        t,
        "    angular noise          {scale:>8.2} x   (azimuth {:.1} deg, elevation {:.1} deg; configured {:.1}, {:.1})",
        scale * radar.azimuth_sigma_deg,
        scale * radar.elevation_sigma_deg,
        radar.azimuth_sigma_deg,
        radar.elevation_sigma_deg
    )?;
    // Beyond what the attenuation models, the Doppler fit is direction-calibrated.
    let calibrated = out.scans.iter().filter(|s| s.value("direction_calibrated") == Some(1.0)).count();
    if calibrated > 0 {
        let scans = out.scans.len();
        writeln!(
            t,
            "    direction-calibrated   {calibrated:>8} of {scans} scans' Doppler updates (docs/rio-models.md)"
        )?;
    }
    Ok(())
}

/// Updates accepted (rejected) per scan stage, then per sensor stage.
fn write_updates(t: &mut String, out: &RunOutput) -> std::fmt::Result {
    writeln!(t, "  updates accepted (rejected), per stage, and its median time per call")?;
    for name in out.scans.first().map_or(Vec::new(), |s| s.stages.iter().map(|st| st.name).collect()) {
        let reports: Vec<&StageReport> = out.scans.iter().filter_map(|s| s.stage(name)).collect();
        write_stage(t, name, &reports)?;
    }
    let mut sensors: Vec<&str> = out.samples.iter().map(|s| s.stage.name).collect();
    sensors.dedup();
    for name in sensors {
        let reports: Vec<&StageReport> =
            out.samples.iter().filter(|s| s.stage.name == name).map(|s| &s.stage).collect();
        write_stage(t, name, &reports)?;
    }
    let promoted: f64 = out.scans.iter().filter_map(|s| s.value("promoted")).sum();
    writeln!(t, "    landmarks promoted     {promoted:>8}")
}

#[cfg(test)]
mod tests {
    use super::{call_time, write_learnt_noise, write_passes};
    use rio::estimator::{ScanReport, StageReport};
    use rio_batch::run::RunOutput;

    /// A run of `scans` scans, the last `calibrated` of them direction-calibrated.
    fn run(scans: usize, calibrated: usize) -> RunOutput {
        let scan = |k: usize| {
            let mut doppler = StageReport::new("doppler");
            doppler.set("learnt_doppler_sigma", 0.05);
            doppler.set("learnt_angle_scale", 3.0);
            doppler.set("direction_calibrated", if k + calibrated >= scans { 1.0 } else { 0.0 });
            ScanReport { stages: vec![doppler], ..ScanReport::default() }
        };
        RunOutput { scans: (0..scans).map(scan).collect(), ..RunOutput::starting_at(sensors::Extrinsics::identity()) }
    }

    #[test]
    fn the_scans_handed_over_to_the_direction_calibrated_update_are_counted() {
        let radar = rio::config::RadarNoiseConfig::default();
        let mut t = String::new();
        write_learnt_noise(&mut t, &run(10, 7), &radar).unwrap();
        assert!(t.contains("direction-calibrated          7 of 10 scans"), "{t}");
        let mut none = String::new();
        write_learnt_noise(&mut none, &run(10, 0), &radar).unwrap();
        assert!(none.contains("angular noise") && !none.contains("direction-calibrated"), "{none}");
    }

    #[test]
    fn runs_again_are_listed_and_a_start_beyond_its_prior_is_said_even_when_not_run_again() {
        use rio_batch::rerun::{CalibrationDeparture, CalibrationPass};
        let pass = |in_prior: f64, in_final: f64| CalibrationPass {
            start: sensors::Extrinsics::identity(),
            departure: CalibrationDeparture { translation_m: 0.3, rotation_deg: 20.0, in_prior, in_final },
            beyond_prior: in_prior > 22.5,
            ruled_out: in_final > 22.5,
        };
        let text = |passes: Vec<CalibrationPass>| {
            let mut t = String::new();
            write_passes(&mut t, &RunOutput { passes, ..run(0, 0) }).unwrap();
            t
        };
        let again = text(vec![pass(96.7, 2049.8), pass(4.2, 188.5), pass(0.0, 0.1)]);
        assert!(again.contains("ran again from what it learnt") && again.contains("run 3 (this output)"), "{again}");
        assert!(again.contains("(χ² 96.7 in the prior's σ, 2049.8 in its own at the end)"), "{again}");
        let once = text(vec![pass(96.7, 2049.8)]);
        assert!(once.contains("beyond its prior") && once.contains("run again from the output's"), "{once}");
        // Within its prior (a loosened one), whatever its own σ says: nothing to say.
        assert_eq!(text(vec![pass(3.0, 60.0)]), "");
    }

    #[test]
    fn short_calls_print_in_microseconds() {
        assert_eq!(call_time(0.196).trim(), "0.196 ms");
        assert_eq!(call_time(0.0004).trim(), "0.40 us");
        assert_eq!(call_time(0.0004).len(), call_time(0.196).len());
    }
}
