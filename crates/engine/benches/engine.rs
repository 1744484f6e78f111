//! One lockstep tick of the in-process engine (measure, N controllers, face integration,
//! metrics, trace rows) on the `face` preset, per support-tick, at N = 10, 100, 500.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use engine::Engine;
use scenario::presets;

fn engine_tick(c: &mut Criterion) {
    let mut group = c.benchmark_group("engine_tick");
    group.sample_size(20);
    for n in [10usize, 100, 500] {
        let mut config = presets::face();
        config.face.supports = n;
        // Long enough that the bench never runs out of ticks.
        config.timing.duration_s = 1e6;
        let mut engine = Engine::new(config.validate().expect("valid"), None).expect("engine");
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                engine.step().expect("step");
            })
        });
    }
    group.finish();
}

criterion_group!(benches, engine_tick);
criterion_main!(benches);
