use teachbots_sim::{Scenario, World, render};

#[test]
fn trails_pictures_and_csv() {
    let s = Scenario::builtin("multi-target").unwrap();
    let mut w = World::new(&s).unwrap();
    for _ in 0..2000 {
        w.step();
    }
    for r in w.robots() {
        let pts = r.trail().points();
        assert!(pts.len() > 50, "{}", pts.len());
        // Consecutive kept points are at least the pen step apart.
        assert!(
            pts.windows(2)
                .all(|p| (p[1].p - p[0].p).len() >= s.pen.min_step - 1e-9)
        );
    }
    let png = render::png(&w, 600).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = render::svg(&w, 600);
    assert!(svg.starts_with("<svg") && svg.contains("robot 7: target ID 7"));
    let csv = render::trails_csv(&w);
    let rows = csv.lines().count() - 1;
    let kept: usize = w
        .robots()
        .iter()
        .map(|r| r.trail().points().len() + 1)
        .sum();
    assert_eq!(rows, kept);
    assert!(csv.starts_with("robot,id,kind,t_ms,x_cm,y_cm\n0,0,chaser,0,"));
}

#[test]
fn trails_stay_bounded_on_long_runs() {
    let mut t = teachbots_sim::pen::Trail::new(0.5, 100);
    for k in 0..100_000u64 {
        t.push(k, teachbots_sim::Vec2::new(k as f64, 0.0));
    }
    assert!(t.points().len() <= 101, "{}", t.points().len());
    // Thinning keeps the newest point; the spacing grows, so the last kept one is recent.
    assert!(t.points().last().unwrap().t_ms > 90_000);
    assert_eq!(t.points()[0].t_ms, 0);
}

#[test]
fn pacer_keeps_simulated_time_to_wall_time_times_speed() {
    let s = Scenario::builtin("follow-training").unwrap();
    let mut w = World::new(&s).unwrap();
    let pacer = teachbots_sim::Pacer::new(w.time_ms(), 4.0);
    let start = std::time::Instant::now();
    for _ in 0..25 {
        w.step(); // 0.8 s simulated = 0.2 s wall at 4x
        pacer.wait(w.time_ms());
    }
    let wall = start.elapsed().as_secs_f64();
    assert!((0.19..1.0).contains(&wall), "{wall}");
}
