//! Issue #12: loading was quadratic in the number of joints (`Robot::index`
//! walked to the root for every link: 1k joints 0.2 s, 10k 14.6 s, 100k
//! unfinished after 120 s). The whole load (URDF text → validated robot →
//! model with the chain to the deepest link) must be linear: 10k joints
//! under 0.5 s and 100k under 5 s on the project's 2-core machine. The bound
//! checked here is that acceptance, asserted in release builds only (what
//! `.ci/run` runs); `cargo bench --bench loading` measures it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::{Duration, Instant};

use jointly::urdf::{LoadOptions, load_urdf_str};

/// A serial chain of `n` revolute joints, 1 mm apart (same as the bench).
fn chain_urdf(n: usize) -> String {
    let mut s = String::with_capacity(220 * n + 64);
    s.push_str("<robot name=\"long\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        s.push_str(&format!(
            "<link name=\"l{i}\"/>\n<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/>\
             <child link=\"l{i}\"/><origin xyz=\"0 0 0.001\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>\
             <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
            i - 1
        ));
    }
    s.push_str("</robot>\n");
    s
}

/// The best of `tries` loads of an `n`-joint chain.
fn load_time(n: usize, tries: usize) -> Duration {
    let text = chain_urdf(n);
    let options = LoadOptions {
        tip: Some(format!("l{n}")),
        ..Default::default()
    };
    (0..tries)
        .map(|_| {
            let start = Instant::now();
            let loaded = load_urdf_str(&text, "chain.urdf", &options).unwrap();
            let took = start.elapsed();
            assert_eq!(loaded.model.dof(), n);
            let tip = loaded.model.chain().fk(loaded.model.home()).unwrap();
            assert!((tip.translation.z - n as f64 * 1e-3).abs() < 1e-6);
            took
        })
        .min()
        .unwrap()
}

#[test]
fn regression_loading_100k_joints_is_linear_not_quadratic() {
    let t1k = load_time(1_000, 3);
    let t10k = load_time(10_000, 3);
    let t100k = load_time(100_000, 2);
    eprintln!("load: 1k {t1k:?}, 10k {t10k:?}, 100k {t100k:?}");
    if cfg!(debug_assertions) {
        // Unoptimised builds are 10-30x slower; the bound is for release.
        return;
    }
    assert!(t10k < Duration::from_millis(500), "10k joints: {t10k:?}");
    assert!(t100k < Duration::from_secs(5), "100k joints: {t100k:?}");
    // Linear, not quadratic: 10x the joints costs far less than 100x the
    // time (quadratic gave 70x from 1k to 10k). Instructions grow 10.0x
    // (callgrind); wall time 10-20x (caches, and the shared machine).
    assert!(t100k < t10k * 50, "10k {t10k:?} -> 100k {t100k:?}");
}
