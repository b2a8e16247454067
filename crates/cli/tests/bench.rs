//! `teachbots bench sim`: the one-core figure is measured the same way whatever `--threads`
//! says, and a large world shows the pool's figure beside it, from the same run.

use serde_json::Value;

use crate::teachbots;

fn rows(threads: &str) -> Vec<Value> {
    let out = teachbots(&[
        "bench",
        "sim",
        "--json",
        "--repeats",
        "1",
        "--scale",
        "0.01",
        "--only",
        "scaled-8,scaled-512",
        "--threads",
        threads,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice::<Value>(&out.stdout)
        .expect("JSON rows")
        .as_array()
        .expect("an array")
        .clone()
}

#[test]
fn the_one_core_figure_does_not_depend_on_threads() {
    for threads in ["1", "2", "0"] {
        let rows = rows(threads);
        assert_eq!(rows.len(), 2, "--threads {threads}: {rows:?}");
        for r in &rows {
            let one = &r["one_core"];
            assert!(
                one["realtime_factor"].as_f64().is_some_and(|x| x > 0.0),
                "--threads {threads}: a one-core figure in every row: {r}"
            );
            assert_eq!(one["threads"], 1, "{r}");
            assert!(r["cpu"].as_str().is_some_and(|c| !c.is_empty()), "{r}");
        }
        // The small world never uses a pool.
        assert!(rows[0]["pool"].is_null(), "{}", rows[0]);
        // The large one shows the pool beside the one-core figure, unless the pool is one
        // thread (then there is nothing else to show).
        let pool = &rows[1]["pool"];
        let cores = std::thread::available_parallelism().map_or(1, usize::from);
        if threads == "1" || (threads == "0" && cores == 1) {
            assert!(pool.is_null(), "{pool}");
        } else {
            assert!(pool["threads"].as_u64().is_some_and(|t| t >= 2), "{pool}");
            assert!(
                pool["realtime_factor"].as_f64().is_some_and(|x| x > 0.0),
                "{pool}"
            );
        }
    }
}
