//! The block between threads: a round trip, a silent support, a held id.

use super::*;
use crate::sync::tick::DoneOutcome;
use std::time::Duration;

#[test]
fn a_tick_round_trip_between_threads() {
    let face = FaceName::new(&format!("unit-sync-{}", std::process::id())).expect("name");
    let plant = LockstepBlock::create(&face, 3, 0xABCD, 5).expect("create");
    let workers: Vec<_> = (0..3)
        .map(|id| {
            let face = face.clone();
            std::thread::spawn(move || {
                let block = LockstepBlock::open(&face).expect("open");
                assert_eq!(block.fingerprint(), 0xABCD);
                // A support that never joined counts as gone and is not waited for.
                block.join(id).expect("join");
                let mut last = 0;
                let mut ticks = 0;
                loop {
                    let Some(g) = block.wait_generation(last, Duration::from_millis(100)) else {
                        continue;
                    };
                    last = g;
                    if block.is_stopped() {
                        return ticks;
                    }
                    ticks += 1;
                    block.complete(id, g);
                }
            })
        })
        .collect();
    while (0..3).any(|j| plant.holder(j) == 0) {
        std::thread::sleep(Duration::from_millis(1));
    }
    for _ in 0..100 {
        let g = plant.begin_tick(3);
        assert_eq!(
            plant.wait_done(g, &[0, 1, 2], Duration::from_secs(10)),
            DoneOutcome::AllDone
        );
    }
    plant.stop();
    for w in workers {
        assert_eq!(w.join().expect("worker"), 100);
    }
    let path = block_path(&face);
    drop(plant);
    assert!(!path.exists(), "the owner removes the block");
}

#[test]
fn a_silent_support_is_reported_missing() {
    let face = FaceName::new(&format!("unit-miss-{}", std::process::id())).expect("name");
    let plant = LockstepBlock::create(&face, 2, 1, 5).expect("create");
    let g = plant.begin_tick(2);
    plant.complete(0, g);
    assert_eq!(
        plant.wait_done(g, &[0, 1], Duration::from_millis(30)),
        DoneOutcome::Missing(vec![1])
    );
}

#[test]
fn a_held_support_id_is_refused_to_another_live_process() {
    let face = FaceName::new(&format!("unit-join-{}", std::process::id())).expect("name");
    let plant = LockstepBlock::create(&face, 2, 1, 5).expect("create");
    plant.join(1).expect("first join");
    // Pretend pid 1 (init, always alive) holds support 0.
    plant.slot(0).pid.store(1, Ordering::Release);
    let err = plant.join(0).expect_err("held by a live process");
    assert!(err.to_string().contains("already held"), "{err}");
    assert!(plant.join(5).is_err());
}

#[test]
fn a_support_that_left_is_not_waited_for() {
    let face = FaceName::new(&format!("unit-left-{}", std::process::id())).expect("name");
    let plant = LockstepBlock::create(&face, 2, 1, 5).expect("create");
    plant.join(0).expect("join");
    plant.join(1).expect("join");
    let g = plant.begin_tick(2);
    plant.complete(0, g);
    plant.leave(1);
    let started = std::time::Instant::now();
    assert_eq!(
        plant.wait_done(g, &[0, 1], Duration::from_secs(30)),
        DoneOutcome::Missing(vec![1])
    );
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "it returned before the deadline"
    );
    assert_eq!(plant.joins(1), 1);
}

/// The block is the face user's alone: no other user may read or bump it.
#[test]
fn only_the_faces_user_may_open_the_block() {
    use std::os::unix::fs::PermissionsExt;
    let face = FaceName::new(&format!("unit-mode-{}", std::process::id())).expect("name");
    let plant = LockstepBlock::create(&face, 2, 1, 5).expect("create");
    let mode = std::fs::metadata(super::block_path(&face))
        .expect("the block's file")
        .permissions()
        .mode();
    assert_eq!(mode & 0o777, 0o600, "mode {mode:o}");
    drop(plant);
}
