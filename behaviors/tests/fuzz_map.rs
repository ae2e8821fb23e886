//! Fuzzing of the map loader with structured inputs (proptest): map YAML files with every
//! field given good, wrong-kind, huge, tiny and non-finite values, and PGM images with
//! hostile headers (huge or zero sizes, odd maxvals, truncated pixel data). A map either
//! loads inside the ranges and the cell limit, or is refused with an error naming the file
//! — never a panic, never an allocation before the size is checked.
//!
//! `PROPTEST_CASES=20000 cargo test -p roomtour-behaviors --test fuzz_map` runs more cases;
//! failures are kept in `behaviors/tests/fuzz_map.proptest-regressions`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use proptest::prelude::*;
use roomtour_behaviors::map::{GreyRule, MapError, parse_map_yaml, read_raster_bytes};

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (-10.0f64..10.0).prop_map(|v| format!("{v:.3}")),
        2 => prop::sample::select(vec![
            "0.05", "1e300", "-1e300", "1e-300", "1e-9", ".nan", ".inf", "0", "1", "2", "-1",
            "\"x\"", "[]", "[1, 2, 3]", "[1e300, 0, 0]", "[0, .nan, 0]", "[1, 2]", "~",
            "trinary", "raw", "scale", "true", "m.pgm",
        ])
        .prop_map(str::to_string),
    ]
}

const FIELDS: &[&str] = &[
    "image",
    "resolution",
    "origin",
    "negate",
    "occupied_thresh",
    "free_thresh",
    "mode",
    "extra",
];

fn map_yaml() -> impl Strategy<Value = String> {
    prop::collection::vec((prop::sample::select(FIELDS), value()), 0..8).prop_map(|fields| {
        let mut seen = std::collections::HashSet::new();
        let mut s = String::new();
        for (k, v) in fields {
            if seen.insert(k) {
                s.push_str(&format!("{k}: {v}\n"));
            }
        }
        s
    })
}

fn pgm() -> impl Strategy<Value = Vec<u8>> {
    (
        prop::sample::select(vec!["P5", "P2", "P6", "P5x"]),
        prop_oneof![
            0u64..40,
            Just(100_000u64),
            Just(u64::MAX),
            Just(4_294_967_296u64)
        ],
        prop_oneof![0u64..40, Just(100_000u64), Just(u64::MAX)],
        prop_oneof![Just(255u64), Just(1), Just(0), Just(65535), Just(70000)],
        prop::collection::vec(any::<u8>(), 0..2000),
    )
        .prop_map(|(magic, w, h, max, data)| {
            let mut b = format!("{magic}\n{w} {h}\n{max}\n").into_bytes();
            b.extend(data);
            b
        })
}

proptest! {
    #[test]
    fn the_map_yaml_parser_accepts_only_values_in_range(text in map_yaml()) {
        let path = Path::new("dir/m.yaml");
        match parse_map_yaml(path, &text) {
            Ok(m) => {
                prop_assert!((0.001..=1.0).contains(&m.resolution), "{text}");
                prop_assert!(m.origin.x.abs() <= 1e5 && m.origin.y.abs() <= 1e5, "{text}");
                prop_assert!(m.free_thresh <= m.occupied_thresh);
            }
            Err(e) => {
                let shown = e.to_string();
                prop_assert!(shown.starts_with("dir/m.yaml"), "{shown}");
                prop_assert!(!shown.contains('\n'), "{shown}");
            }
        }
    }

    #[test]
    fn pgm_headers_never_allocate_past_the_limit(bytes in pgm()) {
        match read_raster_bytes(Path::new("m.pgm"), &bytes, 10_000, GreyRule::Mean) {
            Ok(r) => {
                prop_assert!((r.width as u64) * (r.height as u64) <= 10_000);
                prop_assert_eq!(r.grey.len(), r.width * r.height);
            }
            Err(e) => {
                prop_assert!(e.to_string().starts_with("m.pgm"), "{e}");
                let typed = matches!(
                    e,
                    MapError::TooLarge { .. } | MapError::Corrupt { .. } | MapError::Unsupported { .. }
                );
                prop_assert!(typed, "{e:?}");
            }
        }
    }
}
