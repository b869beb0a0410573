//! `rio simulate`: write a simulated flight as a dataset directory, optionally also as a
//! ROS 1 bag and a ROS 2 MCAP file of the same data.

use super::args::SimulateArgs;
use super::error::{CliError, CliResult};
use rio_sim::{simulate, SimConfig};
use sensors::io::RosWriteOptions;
use std::time::Instant;

/// File names of the containers inside the output directory.
pub const BAG_FILE: &str = "recording.bag";
pub const MCAP_FILE: &str = "recording.mcap";

pub fn simulate_command(args: &SimulateArgs) -> CliResult<()> {
    let mut config = match &args.config {
        Some(path) => {
            SimConfig::from_toml_file(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?
        }
        None => SimConfig::default(),
    };
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    if let Some(s) = args.scenario {
        config.scenario = s.into();
    }
    config.validate()?;
    let began = Instant::now();
    let sim = simulate(&config).map_err(CliError::internal)?;
    sim.write_dataset(&args.out)?;
    let mut written = vec![args.out.display().to_string()];
    let opts = RosWriteOptions::default();
    if args.bag {
        let p = args.out.join(BAG_FILE);
        sim.write_bag(&p, &opts)?;
        written.push(p.display().to_string());
    }
    if args.mcap {
        let p = args.out.join(MCAP_FILE);
        sim.write_mcap(&p, &opts)?;
        written.push(p.display().to_string());
    }
    let mut text = format!(
        "rio: simulated {} (seed {}), {:.1} s, {:.2} m flown, {} scans, {} IMU samples, {:.2} s\n",
        format!("{:?}", config.scenario).to_lowercase(),
        config.seed,
        sim.stats.duration_s,
        sim.stats.flight_length_m,
        sim.scans.len(),
        sim.imu.len(),
        began.elapsed().as_secs_f64()
    );
    for w in written {
        text.push_str(&format!("wrote {w}\n"));
    }
    super::print_stdout(&text);
    Ok(())
}
