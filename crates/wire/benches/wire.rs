//! Cost of the wire's building blocks in one process: an estimate published and received, a
//! measurement slice of N published, a lockstep tick round trip with no work (threads).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use wire::{Estimate, FaceName, FaceServices, LockstepBlock, Measurement, PROTOCOL_VERSION};

fn estimate() -> Estimate {
    Estimate {
        protocol: PROTOCOL_VERSION,
        support: 0,
        fingerprint: 1,
        tick: 0,
        t_s: 0.0,
        z: [0.0; 4],
        phi_hat: 0.0,
        command_v: 0.0,
        active: 0,
        reserved: 0,
    }
}

fn wire_ops(c: &mut Criterion) {
    let face = FaceName::new(&format!("bench-wire-{}", std::process::id())).expect("face");
    let node = FaceServices::node(&face, "bench").expect("node");
    let services = FaceServices::new(&node, face.clone(), 256);
    let publisher = services.estimate_publisher(0).expect("publisher");
    let subscriber = services.estimate_subscriber(0).expect("subscriber");
    let mut group = c.benchmark_group("wire");
    group.bench_function("estimate_send_receive", |b| {
        let mut tick = 0;
        b.iter(|| {
            let mut e = estimate();
            e.tick = tick;
            tick += 1;
            publisher.send_copy(e).expect("send");
            black_box(subscriber.receive().expect("receive").map(|s| s.tick));
        })
    });
    group.bench_function("receive_empty", |b| {
        b.iter(|| black_box(subscriber.receive().expect("receive").is_some()))
    });
    let n = 200;
    let measurements = services
        .measurement_publisher(n)
        .expect("measurement publisher");
    let subs: Vec<_> = (0..n)
        .map(|_| services.measurement_subscriber().expect("subscriber"))
        .collect();
    group.bench_function("measurement_slice_200_to_200_subscribers", |b| {
        b.iter(|| {
            let s = measurements.loan_slice_uninit(n).expect("loan");
            let s = s.write_from_fn(|j| Measurement {
                protocol: PROTOCOL_VERSION,
                support: j as u32,
                fingerprint: 1,
                tick: 0,
                t_s: 0.0,
                position_m: 0.0,
                last_command_v: 0.0,
                flags: 0,
                reserved: 0,
            });
            s.send().expect("send");
            for sub in &subs {
                black_box(
                    sub.receive()
                        .expect("receive")
                        .map(|s| s.payload()[7].position_m),
                );
            }
        })
    });
    group.finish();

    let block = LockstepBlock::create(&face, 1, 1).expect("block");
    let worker = {
        let face = face.clone();
        std::thread::spawn(move || {
            let b = LockstepBlock::open(&face).expect("open");
            let mut last = b.generation();
            loop {
                let Some(g) = b.wait_generation(last, Duration::from_millis(100)) else {
                    continue;
                };
                last = g;
                if b.is_stopped() {
                    return;
                }
                b.complete(0, g);
            }
        })
    };
    c.bench_function("lockstep_round_trip_1_thread", |b| {
        b.iter(|| {
            let g = block.begin_tick(1);
            black_box(block.wait_done(g, &[0], Duration::from_secs(5)));
        })
    });
    block.stop();
    let _ = worker.join();
    drop((publisher, subscriber, measurements, subs, block));
    drop(node);
    wire::services::remove_face_files(&face);
}

criterion_group!(benches, wire_ops);
criterion_main!(benches);
