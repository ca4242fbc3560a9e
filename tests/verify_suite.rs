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
    // The README states the suite's size; a check added or dropped changes it there too.
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let stated = format!("({} checks)", report.checks.len());
    assert!(
        readme.matches(&stated).count() >= 2,
        "README.md should say {stated} where it names the verification suite"
    );
}
