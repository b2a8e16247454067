use teachbots_lab::plot::*;

fn is_png(p: &std::path::Path) -> bool {
    let b = std::fs::read(p).unwrap();
    b.len() > 2000 && b.starts_with(b"\x89PNG\r\n\x1a\n")
}

#[test]
fn figures_are_drawn() {
    let dir = crate::temp_dir("plot");
    let line = dir.join("line.png");
    let s = |label: &str, k: f64| Series {
        label: label.into(),
        points: (0..100)
            .map(|i| (f64::from(i), (f64::from(i) * k).sin() * 10.0 + f64::from(i)))
            .collect(),
    };
    line_chart(
        &line,
        "Reward per robot",
        "time (s)",
        "cumulative reward",
        &[s("robot 1", 0.1), s("robot 2", 0.2)],
    )
    .unwrap();
    assert!(is_png(&line));
    let hist = dir.join("hist.png");
    let vals: Vec<f64> = (0..300).map(|i| f64::from((i * 37) % 120)).collect();
    histogram(
        &hist,
        "Capture times",
        "seconds",
        &vals,
        5.0,
        &[("paper mean 43.7 s".into(), 43.7)],
    )
    .unwrap();
    assert!(is_png(&hist));
    let heat = dir.join("heat.png");
    let rows: Vec<Vec<u8>> = (0..9)
        .map(|s| (0..4).map(|a| ((s * 31 + a * 57) % 241) as u8).collect())
        .collect();
    let labels: Vec<String> = (0..9)
        .map(|i| {
            teachbots_brain::FollowState::from_index(i)
                .label()
                .to_string()
        })
        .collect();
    qtable_heatmap(
        &heat,
        "Follow table",
        &labels,
        &["right", "left", "forward", "stop"],
        &rows,
    )
    .unwrap();
    assert!(is_png(&heat));
    // Nothing but the three figures is left in the folder (the temporary files were renamed).
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 3);
    if let Ok(keep) = std::env::var("TEACHBOTS_KEEP_FIGURES") {
        for f in ["line.png", "hist.png", "heat.png"] {
            std::fs::copy(dir.join(f), std::path::Path::new(&keep).join(f)).unwrap();
        }
    }
}
