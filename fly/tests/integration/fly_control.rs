//! The quadrotor model and the cascaded controller with perfect state feedback (no
//! estimator): exact hover equilibrium, rest on the ground, step responses, the mission.

use nalgebra::Vector3;
use rio_fly::{
    ControlState, Controller, Gains, LandingConfig, Mission, MotorCommand, Quadrotor, QuadrotorParams, Setpoint,
};
use rio_sim::MissionConfig;
use sensors::trajectory::Trajectory;

fn truth(q: &Quadrotor) -> ControlState {
    ControlState { p: q.p, v: q.v, q: q.q, w: q.w }
}

/// Flies `seconds` with the controller at 200 Hz on the true state and physics at 1 kHz.
fn fly_perfect(
    quad: &mut Quadrotor,
    ctrl: &mut Controller,
    seconds: f64,
    sp: &dyn Fn(f64) -> Setpoint,
) -> Vec<(f64, Vector3<f64>, Vector3<f64>)> {
    let mut log = Vec::new();
    let steps = (seconds * 1000.0).round() as usize;
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        if k % 5 == 0 {
            let s = sp(t);
            let out = ctrl.update(&s, &truth(quad), 0.005, true);
            quad.command(out.command);
            log.push((t, quad.p, s.p));
        }
        quad.step(1e-3);
    }
    log
}

#[test]
fn hover_with_perfect_feedback_is_an_exact_equilibrium() {
    let params = QuadrotorParams::default();
    let p0 = Vector3::new(0.3, -0.2, 1.0);
    let mut quad = Quadrotor::hovering(params.clone(), p0, 0.4).unwrap();
    let mut ctrl = Controller::new(Gains::default(), &params).unwrap();
    let sp = Setpoint::hold(p0, 0.4);
    let out = ctrl.update(&sp, &truth(&quad), 0.005, true);
    match out.command {
        MotorCommand::Wrench { thrust, torque } => {
            assert!((thrust - params.weight()).abs() < 1e-9, "hover thrust {thrust} vs weight {}", params.weight());
            assert!(torque.norm() < 1e-9, "torque {torque}");
        }
        other => panic!("unexpected command {other:?}"),
    }
    fly_perfect(&mut quad, &mut ctrl, 10.0, &|_| sp);
    assert!((quad.p - p0).norm() < 1e-9, "drifted to {}", quad.p);
    assert!(quad.v.norm() < 1e-9 && quad.w.norm() < 1e-9);
    assert!(quad.tilt() < 1e-9);
}

#[test]
fn on_the_ground_it_rests_and_the_imu_reads_gravity() {
    let mut quad = Quadrotor::on_ground(QuadrotorParams::default(), Vector3::zeros(), 0.0).unwrap();
    for cmd in [MotorCommand::Disarmed, MotorCommand::Idle] {
        quad.command(cmd);
        for _ in 0..2000 {
            quad.step(1e-3);
        }
        assert_eq!(quad.p, Vector3::zeros());
        assert!(quad.on_ground);
        let f = quad.kinematics().specific_force();
        assert!((f - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12, "specific force {f}");
    }
    // Full thrust lifts it off.
    quad.command(MotorCommand::Wrench { thrust: 30.0, torque: Vector3::zeros() });
    for _ in 0..500 {
        quad.step(1e-3);
    }
    assert!(quad.p.z > 0.1 && !quad.on_ground, "z = {}", quad.p.z);
}

#[test]
fn rotor_limits_clip_the_command() {
    let params = QuadrotorParams::default();
    let mut quad = Quadrotor::hovering(params.clone(), Vector3::new(0.0, 0.0, 1.0), 0.0).unwrap();
    quad.command(MotorCommand::Wrench { thrust: 100.0, torque: Vector3::new(0.0, 0.0, 1.0) });
    for _ in 0..1000 {
        quad.step(1e-3);
    }
    let (thrust, _) = quad.wrench();
    assert!((thrust - 4.0 * params.rotor_thrust_max_n).abs() < 1e-6, "thrust {thrust}");
    assert!(Quadrotor::on_ground(QuadrotorParams { mass_kg: -1.0, ..params }, Vector3::zeros(), 0.0).is_err());
}

#[test]
fn steps_in_position_and_yaw_are_tracked() {
    let params = QuadrotorParams::default();
    let p0 = Vector3::new(0.0, 0.0, 1.0);
    let mut quad = Quadrotor::hovering(params.clone(), p0, 0.0).unwrap();
    let mut ctrl = Controller::new(Gains::default(), &params).unwrap();
    let goal = Vector3::new(1.0, 0.5, 1.3);
    let sp = Setpoint::hold(goal, 0.6);
    let log = fly_perfect(&mut quad, &mut ctrl, 6.0, &|_| sp);
    assert!((quad.p - goal).norm() < 0.01, "after 6 s at {}", quad.p);
    let (_, _, yaw) = quad.q.euler_angles();
    assert!((yaw - 0.6).abs() < 0.01, "yaw {yaw}");
    // Overshoot along x below 15 % of the step; 90 % of the step within 2 s.
    let max_x = log.iter().map(|r| r.1.x).fold(f64::MIN, f64::max);
    assert!(max_x < 1.15, "overshoot to {max_x}");
    let t90 = log.iter().find(|r| r.1.x >= 0.9).map(|r| r.0).unwrap();
    assert!(t90 < 2.0, "90 % after {t90} s");
}

#[test]
fn the_mission_is_flown_and_landed_with_perfect_feedback() {
    let params = QuadrotorParams::default();
    let mission = Mission::new(&MissionConfig::default(), &LandingConfig::default()).unwrap();
    let mut quad = Quadrotor::on_ground(params.clone(), Vector3::zeros(), 0.0).unwrap();
    let mut ctrl = Controller::new(Gains::default(), &params).unwrap();
    let (t0, t1) = (mission.takeoff_time(), mission.landing_time());
    let mut worst: f64 = 0.0;
    let steps = ((t1 + 4.0) * 1000.0) as usize;
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        if k % 5 == 0 && t >= t0 {
            let sp = mission.setpoint(t);
            let out = ctrl.update(&sp, &truth(&quad), 0.005, t > t0 + 1.5 && t < t1);
            quad.command(out.command);
            if t < t1 {
                worst = worst.max((quad.p - sp.p).norm());
            }
        }
        quad.step(1e-3);
    }
    assert!(worst < 0.05, "largest tracking error {worst} m");
    // The descent goes through the ground: it has landed at the start.
    assert!(quad.on_ground, "at {}", quad.p);
    assert!(quad.p.xy().norm() < 0.02, "landed at {}", quad.p);
    let touchdown = quad.last_touchdown_speed.unwrap();
    assert!(touchdown > -0.4, "touched down at {touchdown} m/s");
    // The last waypoint is the approach point above the start, and the trajectory reaches it.
    let end = mission.trajectory.kinematics(t1);
    assert!((end.p - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-9);
}
