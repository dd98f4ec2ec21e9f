//! Acceptance of Table I on the shipped Harmony model (issue 5): the paper's
//! shape for J-IK / PG-IK / CPG-IK, and priority + QP dominating CPG.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;

use jointly::eval::experiment::{Experiment, ExperimentSpec, run_all};
use jointly::eval::output::{TableRow, table_rows};
use jointly::qp::QpKind;
use jointly::solver::Settings;
use jointly::{SolverConfig, SolverKind};

fn rows() -> Vec<TableRow> {
    let model = Arc::new(
        jointly::load("harmony", &Default::default())
            .expect("shipped")
            .model,
    );
    let config = SolverConfig::default();
    let solvers: Vec<_> = SolverKind::all()
        .into_iter()
        .map(|k| k.spec(&config))
        .collect();
    let results = run_all(
        &model,
        &Experiment::ALL,
        &solvers,
        Settings::default(),
        &ExperimentSpec::default(),
        &mut || {},
    )
    .expect("experiment");
    table_rows(&model, &results)
}

fn row(rows: &[TableRow], e: Experiment, s: SolverKind) -> &TableRow {
    rows.iter()
        .find(|r| r.trajectory == e.as_str() && r.solver == s.as_str())
        .expect("row")
}

#[test]
fn table_i_has_the_papers_shape_and_our_solvers_dominate_cpg() {
    let rows = rows();
    assert_eq!(rows.len(), 3 * SolverKind::all().len());
    for e in Experiment::ALL {
        let jik = row(&rows, e, SolverKind::Jik);
        let pg = row(&rows, e, SolverKind::Pg);
        let cpg = row(&rows, e, SolverKind::Cpg);
        // J-IK ignores the couplings: errors of the order of degrees.
        assert!(
            jik.e_theta1_deg >= 1.0 && jik.e_theta2_deg >= 1.0,
            "{e}: {jik:?}"
        );
        // PG: at least 10x below J-IK.
        assert!(pg.e_theta1_deg * 10.0 <= jik.e_theta1_deg, "{e}: {pg:?}");
        assert!(pg.e_theta2_deg * 10.0 <= jik.e_theta2_deg, "{e}: {pg:?}");
        // CPG: within thr_joint = 0.05°, few iterations.
        assert!(
            cpg.e_theta1_deg <= 0.05 && cpg.e_theta2_deg <= 0.05,
            "{e}: {cpg:?}"
        );
        assert!(cpg.iterations_median <= 6.0, "{e}: {cpg:?}");
        for s in [
            SolverKind::Priority,
            SolverKind::Qp(QpKind::Qp),
            SolverKind::Qp(QpKind::Hqp),
        ] {
            let r = row(&rows, e, s);
            assert!(
                r.e_theta1_deg <= 1e-4 && r.e_theta2_deg <= 1e-4,
                "{e} {s}: {r:?}"
            );
            assert!(
                r.iterations_median <= cpg.iterations_median,
                "{e} {s}: {r:?}"
            );
            assert!(
                r.smoothness <= cpg.smoothness,
                "{e} {s}: {r:?} vs cpg {cpg:?}"
            );
        }
        for r in rows.iter().filter(|r| r.trajectory == e.as_str()) {
            assert!(r.e3d_mm <= 0.02, "{e} {}: E3D {}", r.solver, r.e3d_mm);
            assert!(r.smoothness.is_finite());
        }
    }
}
