//! One lockstep tick of the in-process engine (measure, N controllers, face integration,
//! metrics, trace rows), per support-tick: the `face` preset at N = 10, 100, 500, and the
//! full-scale `longwall` preset at N = 150 with every part switched on, and with 20 of its 150
//! supports moving, with the economies and without.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use engine::Engine;
use scenario::config::{Override, RestMode, Schedule};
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

fn differ(supports: [usize; 2]) -> Override {
    Override {
        supports,
        push_resistance_scale: None,
        extra_resistance_n: None,
        supply_pressure_scale: None,
        leakage_scale: None,
        valve_gain_scale: None,
        mass_scale: None,
    }
}

/// The `longwall` preset at N = 150 with every full-scale part on: second-order spool, dead
/// band, flow limit, LuGre resistance with two hard spots, the pan chain, the shared supply,
/// and overrides of every kind. Warmed up for 60 s of simulated time, so the snake has formed
/// (six supports pushing, the first hard spot starving them and locking connectors).
fn longwall_tick(c: &mut Criterion) {
    let mut group = c.benchmark_group("engine_tick_longwall_every_part");
    group.sample_size(20);
    let n = 150;
    let mut config = presets::longwall();
    config.timing.duration_s = 1e5;
    if let Some(r) = &mut config.resistance {
        for (supports, travel_m) in [([2, 6], [-0.38, 0.0]), ([100, 104], [-0.1, 0.2])] {
            r.hard_spots.push(hydraulics::HardSpot {
                supports,
                travel_m,
                ramp_m: 0.05,
                extra_n: 450e3,
            });
        }
    }
    config.overrides = vec![
        Override {
            supply_pressure_scale: Some(0.25),
            ..differ([3, 3])
        },
        Override {
            mass_scale: Some(1.2),
            push_resistance_scale: Some(1.3),
            ..differ([50, 60])
        },
        Override {
            leakage_scale: Some(2.0),
            extra_resistance_n: Some(30e3),
            ..differ([70, 80])
        },
        Override {
            valve_gain_scale: Some(0.8),
            ..differ([90, 95])
        },
    ];
    let mut engine = Engine::new(config.validate().expect("valid"), None).expect("engine");
    while engine.tick() < 60_000 {
        engine.step().expect("step");
    }
    group.throughput(Throughput::Elements(n as u64));
    group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
        b.iter(|| {
            engine.step().expect("step");
        })
    });
    group.finish();
}

/// A full-scale face tick with 20 of 150 supports moving: the `longwall` preset with the
/// shearer at 40 m/min (the snake, 35 m of face, still spans 20 supports, and forms within a
/// minute), warmed up for 60 s, with the economies (`hold`) and without them (`off`) in the
/// same run.
fn longwall_snake(c: &mut Criterion) {
    let mut group = c.benchmark_group("engine_tick_longwall_snake_20_of_150");
    group.sample_size(20);
    for (label, rest) in [("hold", RestMode::Hold), ("off", RestMode::Off)] {
        let mut config = presets::longwall();
        config.timing.duration_s = 1e5;
        if let Schedule::Shearer {
            shearer_speed_m_per_min,
            ..
        } = &mut config.schedule
        {
            *shearer_speed_m_per_min = 40.0;
        }
        config.economy.rest = rest;
        let mut engine = Engine::new(config.validate().expect("valid"), None).expect("engine");
        while engine.tick() < 60_000 {
            engine.step().expect("step");
        }
        group.throughput(Throughput::Elements(150));
        group.bench_function(label, |b| {
            b.iter(|| {
                engine.step().expect("step");
            })
        });
    }
    group.finish();
}

criterion_group!(benches, engine_tick, longwall_tick, longwall_snake);
criterion_main!(benches);
