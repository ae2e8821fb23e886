//! Room segmentation on generated buildings of known layout (exact room counts and areas), on
//! the shipped two-room map, and the segmentation files.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use roomtour_behaviors::map::synthetic::{Building, BuildingSpec, RoomKind, building};
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::segmentation::{
    Method, Params, Segmentation, segment, segment_with, write_labels_png,
};
use roomtour_robot::grid::{Cell, OccupancyGrid};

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
    assert_facts_match_labels(grid, seg);
}

/// Recounts every room's area, bounding box, centroid and neighbours from the label grid cell
/// by cell and compares them with the reported ones.
fn assert_facts_match_labels(grid: &OccupancyGrid, seg: &Segmentation) {
    let k = seg.rooms.len() + 1;
    let (w, h) = (seg.width, seg.height);
    let mut cells = vec![0usize; k];
    let mut sums = vec![(0.0f64, 0.0f64); k];
    let mut bbox = vec![[usize::MAX, usize::MAX, 0, 0]; k];
    let mut touching = vec![std::collections::BTreeSet::new(); k];
    for r in 0..h {
        for c in 0..w {
            let l = seg.label(c, r) as usize;
            if l == 0 {
                continue;
            }
            cells[l] += 1;
            sums[l].0 += c as f64 + 0.5;
            sums[l].1 += r as f64 + 0.5;
            let b = &mut bbox[l];
            *b = [b[0].min(c), b[1].min(r), b[2].max(c), b[3].max(r)];
            for (dc, dr) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (cc, rr) = (c as i64 + dc, r as i64 + dr);
                if cc >= 0 && rr >= 0 {
                    let m = seg.label(cc as usize, rr as usize);
                    if m != 0 && m as usize != l {
                        touching[l].insert(m);
                    }
                }
            }
        }
    }
    let res2 = grid.resolution().powi(2);
    for room in &seg.rooms {
        let l = room.id as usize;
        assert!(cells[l] > 0, "room {l} has no cells");
        assert!(
            (room.area_m2 - cells[l] as f64 * res2).abs() < 1e-9,
            "area of room {l}"
        );
        let b = room.bbox_px;
        assert_eq!(
            [b.min_col, b.min_row, b.max_col, b.max_row],
            bbox[l],
            "bbox of room {l}"
        );
        let n = cells[l] as f64;
        let (x, y) = grid.transform().cell_to_world(sums[l].0 / n, sums[l].1 / n);
        assert!((room.centroid[0] - x).abs() < 1e-6 && (room.centroid[1] - y).abs() < 1e-6);
        let nb: Vec<u32> = touching[l].iter().copied().collect();
        assert_eq!(room.neighbours, nb, "neighbours of room {l}");
    }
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

/// Checks that the labels of `whole` in the rectangle at (`ox`, `oy`) and those of `part`
/// are the same partition: one-to-one, 0 to 0.
fn assert_same_partition(whole: &Segmentation, (ox, oy): (usize, usize), part: &Segmentation) {
    let mut there = std::collections::HashMap::new();
    let mut back = std::collections::HashMap::new();
    for r in 0..part.height {
        for c in 0..part.width {
            let (a, b) = (whole.label(c + ox, r + oy), part.label(c, r));
            assert_eq!(
                *there.entry(a).or_insert(b),
                b,
                "{:?} at ({c}, {r}) of the copy at ({ox}, {oy})",
                part.method
            );
            assert_eq!(
                *back.entry(b).or_insert(a),
                a,
                "{:?} at ({c}, {r}) of the copy at ({ox}, {oy})",
                part.method
            );
        }
    }
    assert_eq!(there.get(&0).copied().unwrap_or(0), 0, "{:?}", part.method);
}

#[test]
fn buildings_in_a_large_unknown_map_segment_as_on_their_own() {
    // Two copies of the default building on the diagonal of a mostly unknown map: each row's
    // free cells lie in one copy, and most of the map is outside every row's free span.
    let b = building(&BuildingSpec::default()).unwrap();
    let (bw, bh) = (b.grid.width(), b.grid.height());
    // Even offsets between the copies: both fall on the work cells' 2 × 2 blocks alike.
    let even = |x: usize| x + x % 2;
    let corners = [(30, 12), (30 + even(bw + 60), 12 + even(bh + 28))];
    let (w, h) = (2 * bw + 130, 2 * bh + 60);
    let mut cells = vec![Cell::Unknown; w * h];
    for &(ox, oy) in &corners {
        for r in 0..bh {
            for c in 0..bw {
                cells[(r + oy) * w + c + ox] = b.grid.get(c, r).unwrap();
            }
        }
    }
    let grid = OccupancyGrid::from_cells(w, h, cells, 0.05, Default::default()).unwrap();
    for method in Method::ALL {
        let alone = segment(&b.grid, method);
        let seg = segment(&grid, method);
        assert_eq!(seg.rooms.len(), 2 * alone.rooms.len(), "{method:?}");
        for &corner in &corners {
            assert_same_partition(&seg, corner, &alone);
        }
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

/// A 10 m × 5 m map at 0.05 m split by a one-cell wall at column `wall` with a 0.8 m door.
fn two_halls(wall: usize) -> OccupancyGrid {
    let (w, h) = (200, 100);
    let mut cells = vec![Cell::Free; w * h];
    for r in 0..h {
        for c in 0..w {
            let border = r < 2 || c < 2 || r >= h - 2 || c >= w - 2;
            let door = (40..56).contains(&r);
            if border || (c == wall && !door) {
                cells[r * w + c] = Cell::Occupied;
            }
        }
    }
    OccupancyGrid::from_cells(w, h, cells, 0.05, Default::default()).unwrap()
}

#[test]
fn one_cell_walls_survive_pooling_wherever_they_fall() {
    let unpooled = Params {
        work_cell_m: 0.0,
        ..Params::default()
    };
    assert_eq!(Params::default().work_factor(0.05), 2);
    assert_eq!(unpooled.work_factor(0.05), 1);
    // An even and an odd column: the wall falls at the start or the end of a 2 × 2 block.
    for wall in [100, 101] {
        let grid = two_halls(wall);
        for method in [Method::DistanceTree, Method::Voronoi, Method::Distance] {
            for params in [Params::default(), unpooled] {
                let seg = segment_with(&grid, method, &params);
                assert_eq!(seg.rooms.len(), 2, "{method} wall {wall} {params:?}");
                assert_room_facts(&grid, &seg);
                // Every free cell belongs to a room, on both sides of the wall.
                for r in 0..grid.height() {
                    for c in 0..grid.width() {
                        if grid.is_free(c, r) {
                            assert_ne!(seg.label(c, r), 0, "{method}: ({c}, {r}) unlabelled");
                        }
                    }
                }
                assert_ne!(seg.label(wall - 1, 20), seg.label(wall + 1, 20));
            }
        }
    }
}

#[test]
fn pooled_segmentation_finds_the_rooms_of_unpooled_segmentation() {
    let b = building(&BuildingSpec {
        furniture: true,
        ..Default::default()
    })
    .unwrap();
    let unpooled = Params {
        work_cell_m: 0.0,
        ..Params::default()
    };
    for method in [Method::DistanceTree, Method::Voronoi] {
        let fine = segment_with(&b.grid, method, &unpooled);
        let pooled = segment(&b.grid, method);
        assert_eq!(fine.rooms.len(), pooled.rooms.len(), "{method}");
        // Rooms correspond one to one, and agree on almost every cell.
        let differ = fine
            .labels
            .iter()
            .zip(&pooled.labels)
            .filter(|(a, b)| a != b)
            .count();
        let mut pairs = std::collections::HashMap::new();
        for (a, p) in fine.labels.iter().zip(&pooled.labels) {
            if *a != 0 && *p != 0 {
                *pairs.entry((*a, *p)).or_insert(0usize) += 1;
            }
        }
        for room in &fine.rooms {
            let (best, n) = pairs
                .iter()
                .filter(|((a, _), _)| *a == room.id)
                .map(|((_, p), n)| (*p, *n))
                .max_by_key(|(_, n)| *n)
                .unwrap();
            let cells = (room.area_m2 / 0.0025).round() as usize;
            assert!(
                n as f64 >= 0.97 * cells as f64,
                "{method}: room {} → {best}",
                room.id
            );
        }
        let labelled = fine.labels.iter().filter(|&&l| l != 0).count();
        assert!(
            differ as f64 <= 0.02 * labelled as f64,
            "{method}: {differ} cells differ"
        );
    }
}

#[test]
fn free_slivers_that_pooling_closes_are_still_rooms() {
    // A diagonal free strip two cells wide (no free 2 × 2 block anywhere) of 2 × 70 cells =
    // 0.35 m², isolated by walls: pooling closes all of it.
    let (w, h) = (90, 90);
    let mut cells = vec![Cell::Occupied; w * h];
    for i in 0..70 {
        cells[(i + 10) * w + i + 10] = Cell::Free;
        cells[(i + 10) * w + i + 11] = Cell::Free;
    }
    let grid = OccupancyGrid::from_cells(w, h, cells, 0.05, Default::default()).unwrap();
    for method in [Method::DistanceTree, Method::Voronoi, Method::Distance] {
        let seg = segment(&grid, method);
        assert_eq!(seg.rooms.len(), 1, "{method}");
        assert!((seg.rooms[0].area_m2 - 0.35).abs() < 1e-9);
        assert_room_facts(&grid, &seg);
    }
    // Smaller than `min_isolated_m2` (0.2 m²): no room, as on the map's own cells.
    let mut cells = vec![Cell::Occupied; w * h];
    for i in 0..30 {
        cells[(i + 10) * w + i + 10] = Cell::Free;
        cells[(i + 10) * w + i + 11] = Cell::Free;
    }
    let grid = OccupancyGrid::from_cells(w, h, cells, 0.05, Default::default()).unwrap();
    assert!(segment(&grid, Method::DistanceTree).rooms.is_empty());
}
