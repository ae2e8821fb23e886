//! Loading maps: map_server YAML with PGM (P5, P2) and PNG images, bare images, and every kind
//! of bad input producing a typed error that names the file and the field.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use roomtour_behaviors::map::{LoadOptions, MapError, load_map};
use roomtour_robot::grid::Cell;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A fresh temporary folder for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roomtour-map-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// A 4×2 P5 image: top row free/occupied/unknown/free, bottom row all free.
fn small_p5() -> Vec<u8> {
    let mut v = b"P5\n# comment\n4 2\n255\n".to_vec();
    v.extend_from_slice(&[254, 0, 205, 255, 255, 255, 255, 255]);
    v
}

#[test]
fn shipped_yaml_map_loads_with_origin_and_resolution() {
    let grid = load_map(&data("two_rooms.yaml"), &LoadOptions::default()).unwrap();
    assert_eq!((grid.width(), grid.height()), (48, 24));
    assert_eq!(grid.resolution(), 0.1);
    assert_eq!(grid.origin().x, -2.0);
    assert_eq!(grid.origin().y, -1.0);
    assert_eq!(grid.get(0, 0), Some(Cell::Unknown));
    assert_eq!(grid.get(2, 2), Some(Cell::Occupied));
    assert_eq!(grid.get(5, 5), Some(Cell::Free));
    // The lower-left corner of the image is the origin.
    let (x, y) = grid.cell_center(0, 23);
    assert!((x - -1.95).abs() < 1e-9 && (y - -0.95).abs() < 1e-9);
}

#[test]
fn p5_and_p2_and_png_give_the_same_cells() {
    let dir = scratch("same");
    write(&dir, "m.pgm", &small_p5());
    write(&dir, "t.pgm", b"P2 4 2 255\n254 0 205 255\n255 255 255 255");
    let img = image::GrayImage::from_raw(4, 2, vec![254, 0, 205, 255, 255, 255, 255, 255]).unwrap();
    img.save(dir.join("m.png")).unwrap();
    let yaml = |img: &str| {
        format!(
            "image: {img}\nresolution: 0.05\norigin: [1.0, 2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
        )
    };
    let mut grids = Vec::new();
    for img in ["m.pgm", "t.pgm", "m.png"] {
        let y = write(&dir, &format!("{img}.yaml"), yaml(img).as_bytes());
        grids.push(load_map(&y, &LoadOptions::default()).unwrap());
    }
    assert_eq!(grids[0].cells(), grids[1].cells());
    assert_eq!(grids[0].cells(), grids[2].cells());
    assert_eq!(
        &grids[0].cells()[..4],
        &[Cell::Free, Cell::Occupied, Cell::Unknown, Cell::Free]
    );
}

#[test]
fn negate_and_raw_mode_follow_map_server() {
    let dir = scratch("negate");
    write(&dir, "m.pgm", &small_p5());
    let y = write(
        &dir,
        "n.yaml",
        b"image: m.pgm\nresolution: 0.05\nnegate: 1\n",
    );
    let g = load_map(&y, &LoadOptions::default()).unwrap();
    assert_eq!(&g.cells()[..2], &[Cell::Occupied, Cell::Free]);
    write(&dir, "raw.pgm", b"P2 3 1 255\n0 100 255");
    let y = write(
        &dir,
        "r.yaml",
        b"image: raw.pgm\nresolution: 0.05\nmode: raw\n",
    );
    let g = load_map(&y, &LoadOptions::default()).unwrap();
    assert_eq!(g.cells(), &[Cell::Free, Cell::Occupied, Cell::Unknown]);
}

#[test]
fn bare_images_use_the_grey_250_rule_for_every_colour_type() {
    let dir = scratch("bare");
    let greys = [250u8, 249, 0, 211];
    let expect = [Cell::Free, Cell::Unknown, Cell::Occupied, Cell::Unknown];
    image::GrayImage::from_raw(4, 1, greys.to_vec())
        .unwrap()
        .save(dir.join("l.png"))
        .unwrap();
    let la: Vec<u8> = greys.iter().flat_map(|&g| [g, 0]).collect();
    image::GrayAlphaImage::from_raw(4, 1, la)
        .unwrap()
        .save(dir.join("la.png"))
        .unwrap();
    let rgb: Vec<u8> = greys.iter().flat_map(|&g| [g, g, g]).collect();
    image::RgbImage::from_raw(4, 1, rgb)
        .unwrap()
        .save(dir.join("rgb.png"))
        .unwrap();
    let rgba: Vec<u8> = greys.iter().flat_map(|&g| [g, g, g, 255]).collect();
    image::RgbaImage::from_raw(4, 1, rgba)
        .unwrap()
        .save(dir.join("rgba.png"))
        .unwrap();
    let wide: Vec<u16> = greys.iter().map(|&g| u16::from(g) * 257).collect();
    image::ImageBuffer::<image::Luma<u16>, _>::from_raw(4, 1, wide)
        .unwrap()
        .save(dir.join("l16.png"))
        .unwrap();
    write(&dir, "p.pgm", b"P2 4 1 255 250 249 0 211");
    for f in ["l.png", "la.png", "rgb.png", "rgba.png", "l16.png", "p.pgm"] {
        let g = load_map(
            &dir.join(f),
            &LoadOptions {
                resolution: 0.1,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(g.cells(), &expect, "{f}");
        assert_eq!(g.resolution(), 0.1);
    }
}

fn err(path: &Path, options: &LoadOptions) -> (MapError, String) {
    let e = load_map(path, options).unwrap_err();
    let msg = e.to_string();
    (e, msg)
}

#[test]
fn missing_image_names_the_image() {
    let dir = scratch("missing");
    let y = write(&dir, "m.yaml", b"image: nothere.pgm\nresolution: 0.05\n");
    let (e, msg) = err(&y, &LoadOptions::default());
    assert!(matches!(e, MapError::Read { .. }), "{e:?}");
    assert!(msg.contains("nothere.pgm"), "{msg}");
    let (e, _) = err(&dir.join("absent.png"), &LoadOptions::default());
    assert!(matches!(e, MapError::Read { .. }));
}

#[test]
fn bad_yaml_fields_are_named() {
    let dir = scratch("fields");
    write(&dir, "m.pgm", &small_p5());
    let cases: [(&str, &str); 7] = [
        ("image: m.pgm\nresolution: fast\n", "resolution"),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [1, 2, east]\n",
            "origin",
        ),
        ("image: m.pgm\nresolution: 0.05\nnegate: 2\n", "negate"),
        ("image: m.pgm\nresolution: 0.05\nmode: fancy\n", "mode"),
        (
            "image: m.pgm\nresolution: 0.05\noccupied_thresh: 1.5\n",
            "occupied_thresh",
        ),
        ("resolution: 0.05\n", "image"),
        ("image: m.pgm\n", "resolution"),
    ];
    for (text, field) in cases {
        let y = write(&dir, "bad.yaml", text.as_bytes());
        let (e, msg) = err(&y, &LoadOptions::default());
        match &e {
            MapError::Field { field: f, .. } => assert_eq!(*f, field, "{text}"),
            other => panic!("{text}: expected a field error, got {other:?}"),
        }
        assert!(msg.contains("bad.yaml") && msg.contains(field), "{msg}");
    }
    let y = write(&dir, "syntax.yaml", b"image: [unclosed\n");
    assert!(matches!(
        err(&y, &LoadOptions::default()).0,
        MapError::Yaml { .. }
    ));
}

#[test]
fn zero_and_negative_resolutions_are_refused() {
    let dir = scratch("res");
    write(&dir, "m.pgm", &small_p5());
    for r in ["0", "-0.05"] {
        let y = write(
            &dir,
            "r.yaml",
            format!("image: m.pgm\nresolution: {r}\n").as_bytes(),
        );
        assert!(matches!(
            err(&y, &LoadOptions::default()).0,
            MapError::Resolution { .. }
        ));
    }
    let p = write(&dir, "m2.pgm", &small_p5());
    for r in [0.0, -1.0, f64::NAN] {
        let (e, _) = err(
            &p,
            &LoadOptions {
                resolution: r,
                ..Default::default()
            },
        );
        assert!(matches!(e, MapError::Resolution { .. }), "{r}");
    }
}

#[test]
fn unsupported_formats_are_named() {
    let dir = scratch("fmt");
    let p = write(&dir, "m.jpg", b"\xff\xd8\xff\xe0 not a map");
    let (e, msg) = err(&p, &LoadOptions::default());
    assert!(matches!(e, MapError::Unsupported { .. }), "{e:?}");
    assert!(msg.contains("m.jpg"), "{msg}");
    let p = write(&dir, "colour.ppm", b"P6 1 1 255\n\x00\x00\x00");
    assert!(matches!(
        err(&p, &LoadOptions::default()).0,
        MapError::Unsupported { .. }
    ));
}

#[test]
fn too_many_cells_are_refused_from_the_header() {
    let dir = scratch("huge");
    // A PGM header announcing 10^10 cells and no data: refused before any pixel buffer.
    let p = write(&dir, "huge.pgm", b"P5\n100000 100000\n255\n");
    let (e, msg) = err(&p, &LoadOptions::default());
    assert!(
        matches!(
            e,
            MapError::TooLarge {
                width: 100000,
                height: 100000,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(msg.contains("huge.pgm"), "{msg}");
    // A PNG whose header announces 60000 × 60000 (only the header and an empty data chunk).
    let mut png = Vec::new();
    {
        let mut enc = png_header(60000, 60000);
        png.append(&mut enc);
    }
    let p = write(&dir, "huge.png", &png);
    let (e, _) = err(&p, &LoadOptions::default());
    assert!(matches!(e, MapError::TooLarge { .. }), "{e:?}");
    // The limit is configurable.
    let p = write(&dir, "small.pgm", &small_p5());
    let (e, _) = err(
        &p,
        &LoadOptions {
            max_cells: 7,
            ..Default::default()
        },
    );
    assert!(matches!(e, MapError::TooLarge { limit: 7, .. }));
    assert!(
        load_map(
            &p,
            &LoadOptions {
                max_cells: 8,
                ..Default::default()
            }
        )
        .is_ok()
    );
}

/// A PNG (8-bit grey) whose header announces `w × h` but whose data is one empty deflate
/// stream: decoding it would need a `w × h` buffer.
fn png_header(w: u32, h: u32) -> Vec<u8> {
    let mut v = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
    let chunks: [(&[u8; 4], &[u8]); 3] = [
        (b"IHDR", &ihdr),
        (b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]),
        (b"IEND", &[]),
    ];
    for (kind, body) in chunks {
        let mut chunk = kind.to_vec();
        chunk.extend_from_slice(body);
        v.extend_from_slice(&(body.len() as u32).to_be_bytes());
        v.extend_from_slice(&chunk);
        v.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    v
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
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

#[test]
fn truncated_and_broken_pgms_are_corrupt() {
    let dir = scratch("trunc");
    let mut short = small_p5();
    short.truncate(short.len() - 3);
    let cases: [(&str, &[u8]); 5] = [
        ("short.pgm", &short),
        ("p2short.pgm", b"P2 4 2 255\n1 2 3"),
        ("noheight.pgm", b"P5 4"),
        ("badmax.pgm", b"P5 1 1 0\n\x00"),
        ("above.pgm", b"P2 1 1 10\n11"),
    ];
    for (name, bytes) in cases {
        let p = write(&dir, name, bytes);
        let (e, msg) = err(&p, &LoadOptions::default());
        assert!(matches!(e, MapError::Corrupt { .. }), "{name}: {e:?}");
        assert!(msg.contains(name), "{msg}");
    }
    let p = write(&dir, "bad.png", b"\x89PNG\r\n\x1a\ngarbage");
    assert!(matches!(
        err(&p, &LoadOptions::default()).0,
        MapError::Corrupt { .. }
    ));
}

#[test]
fn sixteen_bit_pgm_is_scaled() {
    let dir = scratch("p16");
    let p = write(&dir, "w.pgm", b"P5 2 1 65535\n\xff\xff\x00\x00");
    let g = load_map(&p, &LoadOptions::default()).unwrap();
    assert_eq!(g.cells(), &[Cell::Free, Cell::Occupied]);
}
