//! Heap allocations on the estimator's hot path, counted by a global allocator: per IMU
//! sample between scans in steady state, per barometer sample and per radar scan
//! (docs/performance.md, "Allocations").

use rio::stages::BarometerStage;
use rio::{RioConfig, RioEstimator};
use rio_sim::{simulate, Scenario, SimConfig};
use sensors::imu::{init_from_state, ImuState, InitSigmas};
use sensors::Record;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting the allocations (and reallocations) of the thread that
/// asked for it (the test harness's own threads are not counted).
struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn imu_samples_allocate_nothing_in_steady_state_and_scans_a_bounded_amount() {
    let mut cfg = SimConfig::scenario(Scenario::Random, 3);
    cfg.random_flight.flight_s = 12.0;
    let sim = simulate(&cfg).unwrap();
    let (first, pose) = (sim.imu[0], sim.ground_truth[0]);
    let state = ImuState { p: pose.position, q: pose.orientation, ..ImuState::default() };
    let init = init_from_state(first.t, state, &InitSigmas::default());
    let config = RioConfig::default();
    let mut est = RioEstimator::new(config.clone(), &init, first, &sim.extrinsics).unwrap();
    let baro = est.add_sensor_stage(BarometerStage::new(config.barometer.clone())).unwrap();
    let (mut imu_counts, mut baro_counts, mut scan_counts) = (Vec::new(), Vec::new(), Vec::new());
    for r in sim.records() {
        match r {
            Record::Imu(s) if s.t > first.t => {
                let mut reports = Vec::new();
                let n = allocations_during(|| reports = est.push_imu(s).unwrap());
                let samples = est.take_sample_reports().len();
                match (reports.as_slice(), samples) {
                    ([], 0) => imu_counts.push(n),
                    ([], 1) => baro_counts.push(n),
                    ([one], 0) => scan_counts.push((n, one.points_in)),
                    _ => {}
                }
            }
            Record::Radar(scan) => est.push_scan(scan),
            Record::Baro(b) => est.push_sample(&baro, b.t, b),
            _ => {}
        }
    }
    assert!(!baro_counts.is_empty(), "the flight has a barometer");
    // Steady state: the second half of the flight.
    let steady = &imu_counts[imu_counts.len() / 2..];
    let max = steady.iter().max().copied().unwrap_or(0);
    let mean = steady.iter().sum::<usize>() as f64 / steady.len() as f64;
    let mut per_scan: Vec<usize> = scan_counts.iter().map(|c| c.0).collect();
    per_scan.sort_unstable();
    let median_scan = per_scan[per_scan.len() / 2];
    baro_counts.sort_unstable();
    let (median_baro, max_baro) = (baro_counts[baro_counts.len() / 2], baro_counts[baro_counts.len() - 1]);
    let mut points: Vec<usize> = scan_counts.iter().map(|c| c.1).collect();
    points.sort_unstable();
    eprintln!(
        "per IMU sample: mean {mean:.2}, max {max}; per barometer sample: median {median_baro}, max {max_baro}; \
         per scan: median {median_scan}, max {} (median {} points)",
        per_scan[per_scan.len() - 1],
        points[points.len() / 2]
    );
    assert!(max == 0, "allocations per IMU sample in steady state: mean {mean:.2}, max {max}");
    // A barometer sample: its report and its noise matrix (2), and the window's update when
    // one closes (about 40). Its random walk leaves the IMU's deferred cross terms
    // deferred (eskf::Covariance::add_noise), so the IMU samples after it allocate nothing.
    assert!(
        median_baro <= 4 && max_baro <= 200,
        "allocations per barometer sample: median {median_baro}, max {max_baro}"
    );
    // Per scan: about 300 plus 6 per point on this flight (median 532 at 39 points,
    // docs/performance.md); twice that fails, so a change that doubles them is seen.
    for &(n, points) in &scan_counts {
        assert!(n <= 1000 + 12 * points, "{n} allocations for a scan of {points} points");
    }
}
