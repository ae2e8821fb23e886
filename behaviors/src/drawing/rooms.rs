//! Room colours and labels, the same in every picture (segmentation, plan, mission run).

use image::RgbImage;

use super::font::{draw_text, fill_rect};

/// A distinct, light colour for room `id` (golden-angle hue steps).
pub fn room_colour(id: u32) -> [u8; 3] {
    let hue = (f64::from(id) * 137.507_764) % 360.0;
    let (s, v) = if id.is_multiple_of(2) {
        (0.45, 0.95)
    } else {
        (0.6, 0.85)
    };
    let c = v * s;
    let x = c * (1.0 - ((hue / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (hue / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r, g, b].map(|ch| ((ch + m) * 255.0).round() as u8)
}

/// Text scale of the room labels for a `w`×`h` picture: digits about 2 % of the smaller side,
/// at least 5 pixels high.
pub fn label_scale(w: usize, h: usize) -> usize {
    ((w.min(h) as f64 / 250.0).round() as usize).max(1)
}

/// Marks a room's centre (`[column, row]`) with a white square in a black frame and writes its
/// `id` beside it, at text `scale` (see [`label_scale`]).
pub fn draw_room_label(img: &mut RgbImage, [cc, cr]: [usize; 2], id: u32, scale: usize) {
    let dot = scale + 1;
    fill_rect(
        img,
        cc as i64 - dot as i64,
        cr as i64 - dot as i64,
        2 * dot + 1,
        2 * dot + 1,
        [0, 0, 0],
    );
    fill_rect(
        img,
        cc as i64 - (dot as i64 - 1),
        cr as i64 - (dot as i64 - 1),
        2 * dot - 1,
        2 * dot - 1,
        [255, 255, 255],
    );
    let tx = cc as i64 + dot as i64 + 2 * scale as i64;
    let ty = cr as i64 - (5 * scale / 2) as i64;
    draw_text(img, tx, ty, &id.to_string(), scale);
}
