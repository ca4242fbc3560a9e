//! Property-based fuzzing of everything a user hands in: presets, designs, images, recordings.
//! Each property runs 10,000 generated inputs; every input must give a value or a clean refusal, never a
//! panic, and an accepted preset must hold only in-range values.
#![allow(clippy::unwrap_used)] // test helpers may unwrap: a failure is the test failing

use proptest::prelude::*;
use repose::doe::design::DesignFile;
use repose::experiment::formats::recording::Recording;
use repose::experiment::preset::Preset;
use repose::imaging::photo::decode_gray;

const PAPER: &str = include_str!("../presets/paper-anthracite.toml");
const TABLE2: &str = include_str!("../presets/paper-table2.toml");

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        (-1e3f64..1e3).prop_map(|v| v.to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("\"text\"".to_string()),
        Just("[1, 2]".to_string()),
        Just("".to_string()),
        "[ -~]{0,12}",
        any::<i64>().prop_map(|v| v.to_string()),
    ]
}

/// The text with line `line` (mod the line count) given the value `v`, or cut at `cut`, or a junk line.
fn mutate(text: &str, kind: u8, line: usize, v: &str, cut: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let k = line % lines.len();
    match kind % 4 {
        0 => lines
            .iter()
            .enumerate()
            .map(|(i, l)| match (i == k, l.split_once('=')) {
                (true, Some((key, _))) => format!("{key}= {v}"),
                _ => l.to_string(),
            })
            .collect::<Vec<_>>()
            .join("\n"),
        1 => text.chars().take(cut % (text.len() + 1)).collect(),
        2 => {
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            out.insert(k, v.to_string());
            out.join("\n")
        }
        _ => lines
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, l)| *l)
            .collect::<Vec<_>>()
            .join("\n"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn presets_parse_or_refuse_cleanly(kind in any::<u8>(), line in any::<usize>(), v in value(), cut in any::<usize>()) {
        let text = mutate(PAPER, kind, line, &v, cut);
        match Preset::parse(&text, "fuzz.toml", &[]) {
            Ok(p) => {
                prop_assert!((0.0..0.5).contains(&p.materials.coal.poisson));
                prop_assert!(p.materials.coal.shear_modulus_pa > 0.0 && p.materials.steel.shear_modulus_pa > 0.0);
                prop_assert!(p.interactions.coal_coal.restitution > 0.0 && p.interactions.coal_coal.restitution <= 1.0);
                prop_assert!(p.interactions.coal_steel.static_friction >= 0.0);
                prop_assert!(p.particles.size_min_m > 0.0 && p.particles.size_max_m < 0.5 * p.cylinder.diameter_m);
                prop_assert!(p.numerics.dt_fraction_of_rayleigh > 0.0 && p.numerics.dt_fraction_of_rayleigh <= 0.5);
            }
            Err(e) => prop_assert!(e.to_string().contains("fuzz.toml") || e.to_string().contains("--set")),
        }
    }

    #[test]
    fn overrides_parse_or_refuse_cleanly(key in "[a-z_.]{0,40}", v in value()) {
        let set = format!("{key}={v}");
        let _ = Preset::parse(PAPER, "fuzz.toml", &[set]);
    }

    #[test]
    fn designs_parse_or_refuse_cleanly(kind in any::<u8>(), line in any::<usize>(), v in value(), cut in any::<usize>()) {
        let text = mutate(TABLE2, kind, line, &v, cut);
        if let Ok(d) = DesignFile::parse(&text, "fuzz-design.toml") {
            let points = d.points();
            prop_assert!(points.is_ok());
            prop_assert!(d.target_angle_deg > 0.0 && d.target_angle_deg < 90.0 && d.replicates >= 1);
        }
    }

    #[test]
    fn image_bytes_decode_or_refuse_cleanly(prefix in 0u8..3, body in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut bytes = match prefix {
            0 => b"\x89PNG\r\n\x1a\n".to_vec(),
            1 => vec![0xFF, 0xD8, 0xFF, 0xE0],
            _ => Vec::new(),
        };
        bytes.extend_from_slice(&body);
        if let Ok(img) = decode_gray(&bytes, "fuzz.img") {
            let _ = repose::imaging::photo::measure_gray(&img, Default::default());
        }
    }

    #[test]
    fn recordings_parse_or_refuse_cleanly(cut in any::<usize>(), flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..4)) {
        let mut bytes = recording_bytes().to_vec();
        for (at, b) in flips {
            let n = bytes.len();
            bytes[at % n] ^= b;
        }
        let cut = cut % (bytes.len() + 1);
        let _ = Recording::parse(&bytes[..cut], "fuzz.rpr");
    }
}

/// A small valid recording, made once.
fn recording_bytes() -> &'static [u8] {
    use std::sync::OnceLock;
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let out = std::env::temp_dir().join(format!("repose-fuzz-rec-{}", std::process::id()));
        let sets: Vec<String> = [
            "particles.count=3",
            "cylinder.height_m=0.1",
            "stop.post_max_s=0.6",
            "numerics.record_interval_s=0.02",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let preset = Preset::load(std::path::Path::new("presets/demo-fast.toml"), &sets).unwrap();
        let _ = repose::experiment::run::run_and_measure(&preset, Some(&out), 1, None, &mut |_| {});
        let bytes = std::fs::read(out.join("recording.rpr")).unwrap();
        std::fs::remove_dir_all(&out).ok();
        bytes
    })
}

#[test]
fn a_huge_image_is_refused_before_decoding() {
    // A PNG header (signature + IHDR) claiming 100000 x 100000 pixels, and nothing else.
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(b"IHDR");
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
    png.extend_from_slice(&13u32.to_be_bytes());
    png.extend_from_slice(&ihdr);
    png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
    // A few bytes of (bogus) image data and the end chunk, so the decoder reaches its size check.
    for (kind, data) in [
        (&b"IDAT"[..], &[0x78u8, 0x9c, 0x03, 0x00][..]),
        (&b"IEND"[..], &[][..]),
    ] {
        let mut chunk = kind.to_vec();
        chunk.extend_from_slice(data);
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        png.extend_from_slice(&chunk);
        png.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    let err = decode_gray(&png, "huge.png").unwrap_err().to_string();
    assert!(
        err.contains("too large") && err.contains("100000 x 100000"),
        "{err}"
    );
}

fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}
