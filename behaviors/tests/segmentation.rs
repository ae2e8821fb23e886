//! Room segmentation on generated buildings of known layout (exact room counts and areas), on
//! the shipped two-room map, and the segmentation files.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use roomtour_behaviors::map::synthetic::{Building, BuildingSpec, RoomKind, building};
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::segmentation::{Method, Segmentation, segment, write_labels_png};
use roomtour_core::grid::{Cell, OccupancyGrid};

/// Checks that every true room is one segment (at least `min_share` of its floor cells carry
/// one label that no other true room carries) and that the segment's area matches the room's
/// within its door openings plus `slack` of the room's area.
fn assert_matches(b: &Building, seg: &Segmentation, min_share: f64, slack: f64) {
    assert_eq!(
        seg.rooms.len(),
        b.rooms.len(),
        "{:?}: room count",
        seg.method
    );
    let mut used = Vec::new();
    for (k, room) in b.rooms.iter().enumerate() {
        let mut counts = std::collections::HashMap::new();
        for &(c, r) in &room.cells {
            *counts.entry(seg.label(c, r)).or_insert(0usize) += 1;
        }
        let (&label, &n) = counts.iter().max_by_key(|(_, n)| **n).unwrap();
        assert_ne!(label, 0, "{:?}: room {k} unlabelled", seg.method);
        let share = n as f64 / room.cells.len() as f64;
        assert!(
            share >= min_share,
            "{:?}: room {k} ({:?}) only {share:.3} in one segment",
            seg.method,
            room.kind
        );
        assert!(
            !used.contains(&label),
            "{:?}: room {k} shares segment {label}",
            seg.method
        );
        used.push(label);
        let got = seg.room(label).unwrap().area_m2;
        let res2 = b.grid.resolution().powi(2);
        let doors = (b.rooms.iter().map(|r| r.door_cells).sum::<usize>()) as f64 * res2;
        let tolerance = room.area_m2 * slack
            + if room.kind == RoomKind::Office {
                room.door_cells as f64 * res2
            } else {
                doors
            };
        assert!(
            (got - room.area_m2).abs() <= tolerance,
            "{:?}: room {k} area {got:.2} m² vs {:.2} m² (± {tolerance:.2})",
            seg.method,
            room.area_m2
        );
    }
}

fn assert_room_facts(grid: &OccupancyGrid, seg: &Segmentation) {
    for room in &seg.rooms {
        let [c, r] = room.centre_cell;
        assert_eq!(
            grid.get(c, r),
            Some(Cell::Free),
            "centre of room {} is not free",
            room.id
        );
        assert_eq!(
            seg.label(c, r),
            room.id,
            "centre of room {} is outside it",
            room.id
        );
        assert!(room.centre_clearance_m > 0.0);
        let b = room.bbox_px;
        assert!(b.min_col <= c && c <= b.max_col && b.min_row <= r && r <= b.max_row);
        assert!(room.bbox_m.min_x < room.bbox_m.max_x && room.bbox_m.min_y < room.bbox_m.max_y);
        let (x, y) = (room.centre[0], room.centre[1]);
        assert!(room.bbox_m.min_x <= x && x <= room.bbox_m.max_x);
        assert!(room.bbox_m.min_y <= y && y <= room.bbox_m.max_y);
        assert!(!room.neighbours.contains(&room.id));
        for nb in &room.neighbours {
            assert!(
                seg.room(*nb).unwrap().neighbours.contains(&room.id),
                "neighbours are symmetric"
            );
        }
    }
    let total: usize = seg.labels.iter().filter(|&&l| l != 0).count();
    let areas: f64 = seg.rooms.iter().map(|r| r.area_m2).sum();
    assert!((areas - total as f64 * grid.resolution().powi(2)).abs() < 1e-6);
}

#[test]
fn every_method_finds_the_rooms_of_the_default_building() {
    let b = building(&BuildingSpec::default()).unwrap();
    assert_eq!(b.rooms.len(), 17);
    for method in Method::ALL {
        let seg = segment(&b.grid, method);
        assert_matches(&b, &seg, 0.97, 0.03);
        assert_room_facts(&b.grid, &seg);
        // Every office is a neighbour of the corridor system (through its door).
        let corridor = {
            let (c, r) = b.rooms.last().unwrap().cells[0];
            seg.label(c, r)
        };
        assert_eq!(
            seg.room(corridor).unwrap().neighbours.len(),
            16,
            "{method:?}"
        );
    }
}

#[test]
fn the_default_and_voronoi_methods_survive_furniture_and_other_layouts() {
    for (seed, corridors, per_side) in [(1, 2, 4), (7, 1, 6), (42, 3, 3)] {
        let spec = BuildingSpec {
            furniture: true,
            seed,
            corridors,
            offices_per_side: per_side,
            ..Default::default()
        };
        let b = building(&spec).unwrap();
        assert_eq!(b.rooms.len(), corridors * per_side * 2 + 1);
        for method in [Method::default(), Method::Voronoi] {
            let seg = segment(&b.grid, method);
            // Furniture cells enclosed by a room belong to it; cabinets against walls do not.
            assert_matches(&b, &seg, 0.93, 0.06);
            assert_room_facts(&b.grid, &seg);
        }
    }
}

#[test]
fn the_shipped_two_room_map_has_two_rooms() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/two_rooms.yaml");
    let grid = load_map(&path, &LoadOptions::default()).unwrap();
    let seg = segment(&grid, Method::DistanceTree);
    assert_eq!(seg.rooms.len(), 2);
    // 21 × 18 and 20 × 18 free cells of 0.1 m, and the 5 cells of the door between them.
    let mut areas: Vec<f64> = seg.rooms.iter().map(|r| r.area_m2).collect();
    areas.sort_by(f64::total_cmp);
    assert!((areas[0] - 3.6).abs() <= 0.05 + 1e-9, "{areas:?}");
    assert!((areas[1] - 3.78).abs() <= 0.05 + 1e-9, "{areas:?}");
    assert!((areas[0] + areas[1] - 7.43).abs() < 1e-9, "{areas:?}");
    for room in &seg.rooms {
        assert_eq!(room.neighbours.len(), 1);
    }
    assert_room_facts(&grid, &seg);
    // The morphological method keeps rooms smaller than 47 m² whole: one room here.
    assert_eq!(segment(&grid, Method::Morphological).rooms.len(), 1);
}

#[test]
fn maps_without_free_space_have_no_rooms() {
    let grid = OccupancyGrid::filled(30, 20, Cell::Occupied, 0.05, Default::default()).unwrap();
    for method in Method::ALL {
        let seg = segment(&grid, method);
        assert!(seg.rooms.is_empty());
        assert!(seg.labels.iter().all(|&l| l == 0));
    }
}

#[test]
fn free_space_touching_the_image_edge_is_segmented() {
    // One open 6 m × 4 m hall filling the whole image (no walls at all).
    let grid = OccupancyGrid::filled(120, 80, Cell::Free, 0.05, Default::default()).unwrap();
    for method in Method::ALL {
        let seg = segment(&grid, method);
        assert_eq!(seg.rooms.len(), 1, "{method:?}");
        assert!((seg.rooms[0].area_m2 - 24.0).abs() < 1e-9);
        assert_room_facts(&grid, &seg);
    }
}

#[test]
fn label_png_holds_the_room_ids() {
    let b = building(&BuildingSpec::default()).unwrap();
    let seg = segment(&b.grid, Method::default());
    let dir = std::env::temp_dir().join(format!("roomtour-seg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("labels.png");
    write_labels_png(&seg, &path).unwrap();
    let img = image::open(&path).unwrap();
    assert_eq!(img.color(), image::ColorType::L16);
    let img = img.to_luma16();
    assert_eq!(
        (img.width() as usize, img.height() as usize),
        (seg.width, seg.height)
    );
    for (i, px) in img.pixels().enumerate() {
        assert_eq!(u32::from(px.0[0]), seg.labels[i]);
    }
    let picture = roomtour_behaviors::segmentation::picture_png(&b.grid, &seg);
    assert_eq!(
        (picture.width() as usize, picture.height() as usize),
        (seg.width, seg.height)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
