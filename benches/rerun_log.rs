//! Cost of logging a run to a `.rrd` file: single calls (the logger queues them; rerun batches,
//! encodes and writes on its own threads), one whole face step, a columnar series, and a
//! complete short run including the final flush and footer (the sustained rate).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use facetwin::recording_log::{entity_path, LogTarget, Pose, RunLogger, Shape};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

const SUPPORTS: usize = 50;
const CYLINDER_CHANNELS: [&str; 5] = [
    entity_path::STROKE_M,
    entity_path::CAP_PRESSURE_PA,
    entity_path::ROD_PRESSURE_PA,
    entity_path::COMMAND_V,
    entity_path::ERROR_M,
];

/// The entity paths of one face step, built once as the twin would.
struct FacePaths {
    bodies: Vec<String>,
    scalars: Vec<String>,
}

impl FacePaths {
    fn new() -> Self {
        let mut bodies = Vec::new();
        let mut scalars = Vec::new();
        for s in 1..=SUPPORTS {
            bodies.push(entity_path::support_link(s, "base"));
            bodies.push(entity_path::support_link(s, "canopy"));
            bodies.push(entity_path::pan(s));
            for c in CYLINDER_CHANNELS {
                scalars.push(entity_path::support_cylinder(s, "ram", c));
            }
        }
        scalars.push(entity_path::CONVEYOR_STRAIGHTNESS_MAX_MM.to_owned());
        scalars.push(entity_path::SUPPORT_STRAIGHTNESS_RMS_MM.to_owned());
        Self { bodies, scalars }
    }

    fn elements(&self) -> u64 {
        (self.bodies.len() + self.scalars.len()) as u64
    }

    fn log_step(&self, logger: &RunLogger, step: i64) {
        let t_s = step as f64 * 1e-3;
        logger.set_time(t_s, step);
        for (i, body) in self.bodies.iter().enumerate() {
            let pose = Pose::from_translation_m([0.0, i as f32 * 0.6, 1e-3 * step as f32]);
            logger.log_transform(body, pose).expect("transform");
        }
        for (i, scalar) in self.scalars.iter().enumerate() {
            logger.log_scalar(scalar, i as f64 + t_s).expect("scalar");
        }
    }
}

fn open(dir: &Path, name: &str) -> RunLogger {
    let logger =
        RunLogger::new("facetwin-bench", &LogTarget::File(dir.join(name))).expect("open rrd");
    for s in 1..=SUPPORTS {
        logger
            .log_static_shape(
                &entity_path::support_link(s, "canopy"),
                &Shape::Box {
                    half_extents_m: [2.0, 0.74, 0.1],
                },
                Pose::IDENTITY,
                [90, 120, 200, 255],
            )
            .expect("shape");
    }
    logger
}

fn single_calls(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let logger = open(dir.path(), "single.rrd");
    let canopy = entity_path::support_link(1, "canopy");
    let stroke = entity_path::support_cylinder(1, "ram", entity_path::STROKE_M);
    let mut g = c.benchmark_group("rrd_file");
    g.throughput(Throughput::Elements(1));
    let mut step = 0_i64;
    g.bench_function("log_transform", |b| {
        b.iter(|| {
            step += 1;
            logger.set_time(step as f64 * 1e-3, step);
            logger
                .log_transform(
                    &canopy,
                    Pose::from_translation_m([0.0, 0.0, black_box(2.0)]),
                )
                .expect("transform")
        })
    });
    g.bench_function("log_scalar", |b| {
        b.iter(|| {
            step += 1;
            logger.set_time(step as f64 * 1e-3, step);
            logger.log_scalar(&stroke, black_box(0.1)).expect("scalar")
        })
    });
    g.finish();
    logger.flush_and_close().expect("close");
}

fn face_step(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let logger = open(dir.path(), "face.rrd");
    let paths = FacePaths::new();
    let mut g = c.benchmark_group("rrd_file");
    g.throughput(Throughput::Elements(paths.elements()));
    let mut step = 0_i64;
    g.bench_function("face_step_50_supports", |b| {
        b.iter(|| {
            step += 1;
            paths.log_step(&logger, step);
        })
    });
    g.finish();
    logger.flush_and_close().expect("close");
}

fn scalar_series(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let logger = open(dir.path(), "series.rrd");
    let n = 10_000;
    let times_s: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let steps: Vec<i64> = (0..n as i64).collect();
    let values: Vec<f64> = times_s.iter().map(|t| t.sin()).collect();
    let mut g = c.benchmark_group("rrd_file");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("scalar_series_10k", |b| {
        b.iter(|| {
            logger
                .log_scalar_series("/cylinder/1/position_m", &times_s, &steps, &values)
                .expect("series")
        })
    });
    g.finish();
    logger.flush_and_close().expect("close");
}

/// Open, 200 face steps, flush and footer: what a run actually waits for.
fn whole_run(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("tempdir");
    let paths = FacePaths::new();
    let steps = 200;
    let mut g = c.benchmark_group("rrd_file");
    g.sample_size(10);
    g.throughput(Throughput::Elements(paths.elements() * steps as u64));
    g.bench_function("run_200_face_steps_closed", |b| {
        b.iter(|| {
            let logger = open(dir.path(), "run.rrd");
            for step in 0..steps {
                paths.log_step(&logger, step);
            }
            logger.flush_and_close().expect("close");
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = single_calls, face_step, scalar_series, whole_run
}
criterion_main!(benches);
