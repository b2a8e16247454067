use teachbots_sim::{Scenario, World};

fn hash_after(name: &str, steps: u32, seed: Option<u64>) -> u64 {
    let mut s = Scenario::builtin(name).unwrap();
    if let Some(seed) = seed {
        s.seed = seed;
    }
    let mut w = World::new(&s).unwrap();
    for _ in 0..steps {
        w.step();
    }
    w.pose_hash()
}

/// Golden pose hashes after 1 000 control steps (32 s) of each built-in with its own seed.
///
/// Renew only when a change to the simulator, the scenarios or the brain is meant to change
/// trajectories: run `cargo test -p teachbots-sim --test tests golden -- --nocapture`, check
/// the printed hashes and paste them here (and say why in the commit).
#[test]
fn golden_hashes() {
    let golden = [
        ("open", 0xee49_dc4c_eb08_1e25_u64),
        ("follow-training", 0x88f0_5db7_4f9e_895f),
        ("multi-target", 0x905b_082a_7978_1857),
    ];
    let mut bad = Vec::new();
    for (name, want) in golden {
        let got = hash_after(name, 1000, None);
        println!("golden {name}: 0x{got:016x}");
        if got != want {
            bad.push(format!("{name}: got 0x{got:016x}, want 0x{want:016x}"));
        }
    }
    assert!(bad.is_empty(), "pose hashes changed: {bad:?}");
}

#[test]
fn same_seed_same_trajectory_different_seed_different() {
    for name in ["open", "multi-target"] {
        let a = hash_after(name, 300, Some(7));
        let b = hash_after(name, 300, Some(7));
        let c = hash_after(name, 300, Some(8));
        assert_eq!(a, b, "{name}: same seed must give the same poses");
        assert_ne!(a, c, "{name}: another seed should give other poses");
    }
}

/// A trial re-run alone gives the same trajectory as the same trial reached after others,
/// and a cloned world continues identically.
#[test]
fn trials_are_independent_and_clones_continue_identically() {
    let s = Scenario::builtin("multi-target").unwrap();
    let mut a = World::new(&s).unwrap();
    for _ in 0..200 {
        a.step();
    }
    a.reset_trial(3).unwrap();
    let mut b = World::new(&s).unwrap();
    b.reset_trial(3).unwrap();
    for _ in 0..200 {
        a.step();
        b.step();
    }
    assert_eq!(a.pose_hash(), b.pose_hash());
    let mut c = b.clone();
    for _ in 0..100 {
        b.step();
        c.step();
    }
    assert_eq!(b.pose_hash(), c.pose_hash());
    // Random placement differs between trials.
    let mut d = World::new(&s).unwrap();
    let p0 = d.robots()[0].position();
    d.reset_trial(1).unwrap();
    assert_ne!(p0, d.robots()[0].position());
}

/// A large world (past `PARALLEL_MIN_ROBOTS`) runs its sense and control work on rayon's pool;
/// the trajectories must be bit-for-bit those of the serial path, captures included.
#[test]
fn parallel_steps_match_serial_steps_bit_for_bit() {
    use teachbots_sim::world::PARALLEL_MIN_ROBOTS;
    let s = teachbots_sim::bench::scaled(2 * PARALLEL_MIN_ROBOTS).unwrap();
    let pool = two_threads();
    let mut par = World::new(&s).unwrap();
    let mut ser = World::new(&s).unwrap();
    ser.set_parallel(false);
    assert_eq!(ser.threads(), 1);
    pool.install(|| assert_eq!(par.threads(), 2));
    for step in 0..300 {
        pool.install(|| par.step());
        ser.step();
        if step % 50 == 0 {
            assert_eq!(par.pose_hash(), ser.pose_hash(), "after {step} steps");
        }
    }
    println!(
        "scaled-{} serial hash: 0x{:016x}",
        s.robots.len(),
        ser.pose_hash()
    );
    // The serial simulator's hash (renewed with the brain's defaults: gentle follow turns,
    // the wide centre band, 1 s holds).
    assert_eq!(ser.pose_hash(), 0xe008_8645_379e_ac7a);
    assert_eq!(par.pose_hash(), ser.pose_hash());
    assert_eq!(par.captures(), ser.captures());
    for (a, b) in par.robots().iter().zip(ser.robots()) {
        assert_eq!(a.raw(), b.raw());
        assert_eq!(a.contacts(), b.contacts());
    }
}

/// A pool of two threads, even where the test runner's would have one.
fn two_threads() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
}

/// From `PHYSICS_PARALLEL_MIN_ROBOTS` robots on, the act phase and the sub-steps run on the
/// pool too: the same bits as serial steps.
#[test]
fn parallel_physics_matches_serial_physics_bit_for_bit() {
    use teachbots_sim::world::PHYSICS_PARALLEL_MIN_ROBOTS;
    let s = teachbots_sim::bench::scaled(PHYSICS_PARALLEL_MIN_ROBOTS).unwrap();
    let pool = two_threads();
    let mut par = World::new(&s).unwrap();
    let mut ser = World::new(&s).unwrap();
    ser.set_parallel(false);
    for step in 0..12 {
        pool.install(|| par.step());
        ser.step();
        assert_eq!(par.pose_hash(), ser.pose_hash(), "after {step} steps");
    }
    for (a, b) in par.robots().iter().zip(ser.robots()) {
        assert_eq!(a.raw(), b.raw());
        assert_eq!(
            a.wheel_speeds().map(f64::to_bits),
            b.wheel_speeds().map(f64::to_bits)
        );
    }
}

/// A sibling (`World::sibling`, which shares the fixed parts) is the world `World::new` then
/// `reset_trial` builds, step for step, whatever the world it came from learned or was set to.
#[test]
fn a_sibling_is_the_world_built_anew() {
    let s = Scenario::builtin("follow-training").unwrap();
    let mut a = World::new(&s).unwrap();
    let mut cfg = *a.config();
    cfg.hold_steps = cfg.hold_steps.wrapping_add(3);
    a.set_config(cfg);
    a.set_mode(
        0,
        teachbots_brain::Mode {
            learn_avoid: true,
            learn_follow: true,
        },
    )
    .unwrap();
    for _ in 0..300 {
        a.step();
    }
    let mut sib = a.sibling(5).unwrap();
    let mut new = World::new(&s).unwrap();
    new.reset_trial(5).unwrap();
    assert_eq!(sib.config(), new.config());
    for _ in 0..500 {
        sib.step();
        new.step();
    }
    assert_eq!(sib.pose_hash(), new.pose_hash());
    assert_eq!(sib.captures(), new.captures());
    for (x, y) in sib.robots().iter().zip(new.robots()) {
        assert_eq!(x.raw(), y.raw());
        assert_eq!(x.contacts(), y.contacts());
    }
    assert_eq!(sib.statics(), new.statics());
}

/// The sense phase's buffers belong to the thread, not the world: worlds of different sizes
/// stepped in turn on one thread move exactly as each stepped alone.
#[test]
fn worlds_stepped_in_turn_move_as_each_alone() {
    let small = Scenario::builtin("multi-target").unwrap();
    let large = teachbots_sim::bench::scaled(40).unwrap();
    let (mut a, mut b) = (World::new(&small).unwrap(), World::new(&large).unwrap());
    b.set_parallel(false);
    for _ in 0..300 {
        a.step();
        b.step();
    }
    let (mut a1, mut b1) = (World::new(&small).unwrap(), World::new(&large).unwrap());
    b1.set_parallel(false);
    for _ in 0..300 {
        a1.step();
    }
    for _ in 0..300 {
        b1.step();
    }
    assert_eq!(a.pose_hash(), a1.pose_hash());
    assert_eq!(b.pose_hash(), b1.pose_hash());
}
