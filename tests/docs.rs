//! Documents that must agree with the code: the preset key table of `docs/interfaces.md` is the field
//! table (`experiment::preset::fields::FIELDS`) written out. When a field changes, regenerate the
//! table with `REPOSE_WRITE_DOCS=1 cargo test --release --test docs` and commit the document.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use std::path::Path;

use repose::experiment::preset::fields::{FIELDS, Section};

const START: &str = "<!-- preset-fields: generated from FIELDS by tests/docs.rs -->";
const END: &str = "<!-- /preset-fields -->";

/// Every numeric key with its symbol, unit, allowed values and help, in the app's section order.
fn table() -> String {
    let mut out =
        String::from("| key | symbol | unit | allowed | what it is |\n|---|---|---|---|---|\n");
    for section in Section::ALL {
        for f in FIELDS.iter().filter(|f| f.section == section) {
            let cell = |s: &str| s.replace('|', "\\|");
            out += &format!(
                "| `{}` | {} | {} | {} | {} |\n",
                f.key,
                cell(f.symbol),
                cell(f.unit),
                cell(f.allowed),
                cell(f.help)
            );
        }
    }
    out
}

#[test]
fn the_interfaces_preset_table_is_the_field_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/interfaces.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let start = text
        .find(START)
        .expect("docs/interfaces.md has the generated table's start marker");
    let end = text
        .find(END)
        .expect("docs/interfaces.md has the generated table's end marker");
    let body = &text[start + START.len()..end];
    let wanted = format!("\n{}", table());
    if std::env::var_os("REPOSE_WRITE_DOCS").is_some() {
        let new = format!("{}{wanted}{}", &text[..start + START.len()], &text[end..]);
        std::fs::write(&path, new).unwrap();
        return;
    }
    assert_eq!(
        body, wanted,
        "docs/interfaces.md's preset key table differs from FIELDS: regenerate it with \
         REPOSE_WRITE_DOCS=1 cargo test --release --test docs"
    );
    // Every key the table lists is one the preset reader accepts (an override of it parses).
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/paper-anthracite.toml");
    let preset = repose::experiment::preset::Preset::load(&paper, &[]).unwrap();
    for f in FIELDS {
        let v = f.value(&preset.preset);
        repose::experiment::preset::Preset::load(&paper, &[format!("{}={v}", f.key)])
            .unwrap_or_else(|e| panic!("{}: {e}", f.key));
    }
}
