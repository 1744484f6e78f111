//! Cost of the wire's building blocks in one process: a command (with its estimate) published
//! and received, a measurement slice of N published to N subscribers, a lockstep tick round
//! trip with no work (threads).

use std::hint::black_box;
use std::time::Duration;

use control::ControlOutput;
use criterion::{Criterion, criterion_group, criterion_main};
use wire::{Command, FaceName, FaceServices, Header, LockstepBlock, Measurement, Planning};

fn wire_ops(c: &mut Criterion) {
    let face = FaceName::new(&format!("bench-wire-{}", std::process::id())).expect("face");
    let services = FaceServices::join(&face, "bench", 256).expect("node");
    let sender = services.command_sender(0).expect("publisher");
    let receiver = services.command_receiver(0).expect("subscriber");
    let mut group = c.benchmark_group("wire");
    group.bench_function("command_send_receive", |b| {
        let mut tick = 0;
        b.iter(|| {
            let e = Command::new(
                Header::new(0, 1, 1, tick, 0.0),
                &ControlOutput::default(),
                &Planning::default(),
                None,
                false,
            );
            tick += 1;
            sender.send(e).expect("send");
            black_box(receiver.receive().expect("receive").map(|e| e.header.tick));
        })
    });
    group.bench_function("receive_empty", |b| {
        b.iter(|| black_box(receiver.receive().expect("receive").is_some()))
    });
    let n = 200;
    let measurements = services
        .measurement_sender(n)
        .expect("measurement publisher");
    let subs: Vec<_> = (0..n)
        .map(|_| services.measurement_receiver().expect("subscriber"))
        .collect();
    group.bench_function("measurement_slice_200_to_200_subscribers", |b| {
        b.iter(|| {
            measurements
                .send(|j| Measurement::new(Header::new(j, 1, 1, 0, 0.0), 0.0, 0.0, 0, None))
                .expect("send");
            for sub in &subs {
                black_box(
                    sub.latest(7)
                        .expect("receive")
                        .map(|r| r.measurement.position_m),
                );
            }
        })
    });
    group.finish();

    let block = LockstepBlock::create(&face, 1, 1, 1).expect("block");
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
    drop((sender, receiver, measurements, subs, block, services));
    wire::services::remove_face_files(&face);
}

criterion_group!(benches, wire_ops);
criterion_main!(benches);
