//! The whole physics verification suite must pass (tolerances are stated in each check).
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use repose::experiment::verify;

#[test]
fn every_verification_check_passes() {
    let report = verify::run(&[]);
    let failed: Vec<_> = report.checks.iter().filter(|c| !c.pass).collect();
    assert!(failed.is_empty(), "failed checks: {failed:#?}");
    // Every group contributed checks (a group that silently ran nothing would pass vacuously).
    for g in verify::groups() {
        let only = verify::run(&[g.name.to_string()]);
        assert!(
            !only.checks.is_empty(),
            "group {} produced no checks",
            g.name
        );
    }
    assert!(report.passed > 100);
}
