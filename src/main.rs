//! The `rio` command-line program.
//!
//! The simulator, `rio run`, evaluation and reports are the subject of later
//! work (issues 4 to 6); for now the command describes the workspace and
//! runs the framework's example filter when asked.

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") || !args.is_empty() {
        println!(
            "rio: radar-inertial odometry\n\nUSAGE: rio\n\nThe estimator, simulator and evaluation are not built yet;"
        );
        println!("see README.md. Run the framework's example filter with:\n  cargo run --release --example mocap_imu");
        std::process::exit(if args.iter().any(|a| a == "-h" || a == "--help") { 0 } else { 2 });
    }
    println!("rio: radar-inertial odometry (workspace status)");
    println!("  framework/  eskf: generic manifold error-state EKF        ready");
    println!("  sensors/    IMU model, data types, recordings I/O        ready");
    println!("  rio/        radar plug-in set and estimator              not yet");
    println!("Try: cargo run --release --example mocap_imu");
}
