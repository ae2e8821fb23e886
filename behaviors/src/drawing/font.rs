//! A tiny 3×5 bitmap font (digits, capital letters and a few signs) for the labels and legends
//! of the pictures; lower-case letters are drawn as capitals.

use image::{Rgb, RgbImage};

/// Fills a `w`×`h` rectangle with top-left (`x`, `y`), clipped to the image.
pub fn fill_rect(img: &mut RgbImage, x: i64, y: i64, w: usize, h: usize, rgb: [u8; 3]) {
    for yy in y.max(0)..(y + h as i64).min(i64::from(img.height())) {
        for xx in x.max(0)..(x + w as i64).min(i64::from(img.width())) {
            img.put_pixel(xx as u32, yy as u32, Rgb(rgb));
        }
    }
}

/// The 3×5 bitmap of `c`, one row per entry (bit 2 = left column); `None` if not drawable.
fn glyph(c: char) -> Option<[u8; 5]> {
    Some(match c.to_ascii_uppercase() {
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b111, 0b001, 0b111, 0b100, 0b111],
        '3' => [0b111, 0b001, 0b111, 0b001, 0b111],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b111, 0b001, 0b111],
        '6' => [0b111, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b010, 0b010, 0b010],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b111],
        'A' => [0b010, 0b101, 0b111, 0b101, 0b101],
        'B' => [0b110, 0b101, 0b110, 0b101, 0b110],
        'C' => [0b011, 0b100, 0b100, 0b100, 0b011],
        'D' => [0b110, 0b101, 0b101, 0b101, 0b110],
        'E' => [0b111, 0b100, 0b110, 0b100, 0b111],
        'F' => [0b111, 0b100, 0b110, 0b100, 0b100],
        'G' => [0b011, 0b100, 0b101, 0b101, 0b011],
        'H' => [0b101, 0b101, 0b111, 0b101, 0b101],
        'I' => [0b111, 0b010, 0b010, 0b010, 0b111],
        'J' => [0b001, 0b001, 0b001, 0b101, 0b010],
        'K' => [0b101, 0b101, 0b110, 0b101, 0b101],
        'L' => [0b100, 0b100, 0b100, 0b100, 0b111],
        'M' => [0b101, 0b111, 0b111, 0b101, 0b101],
        'N' => [0b110, 0b101, 0b101, 0b101, 0b101],
        'O' => [0b010, 0b101, 0b101, 0b101, 0b010],
        'P' => [0b110, 0b101, 0b110, 0b100, 0b100],
        'Q' => [0b010, 0b101, 0b101, 0b110, 0b011],
        'R' => [0b110, 0b101, 0b110, 0b101, 0b101],
        'S' => [0b011, 0b100, 0b010, 0b001, 0b110],
        'T' => [0b111, 0b010, 0b010, 0b010, 0b010],
        'U' => [0b101, 0b101, 0b101, 0b101, 0b111],
        'V' => [0b101, 0b101, 0b101, 0b101, 0b010],
        'W' => [0b101, 0b101, 0b111, 0b111, 0b101],
        'X' => [0b101, 0b101, 0b010, 0b101, 0b101],
        'Y' => [0b101, 0b101, 0b010, 0b010, 0b010],
        'Z' => [0b111, 0b001, 0b010, 0b100, 0b111],
        '-' => [0b000, 0b000, 0b111, 0b000, 0b000],
        ',' => [0b000, 0b000, 0b000, 0b010, 0b100],
        '.' => [0b000, 0b000, 0b000, 0b000, 0b010],
        ':' => [0b000, 0b010, 0b000, 0b010, 0b000],
        '/' => [0b001, 0b001, 0b010, 0b100, 0b100],
        '(' => [0b010, 0b100, 0b100, 0b100, 0b010],
        ')' => [0b010, 0b001, 0b001, 0b001, 0b010],
        ' ' => [0; 5],
        _ => return None,
    })
}

/// Width in pixels of `text` drawn at `scale` (without the white box around it).
pub fn text_width(text: &str, scale: usize) -> usize {
    let n = text.chars().filter(|&c| glyph(c).is_some()).count();
    (n * 4).saturating_sub(1) * scale
}

/// Height in pixels of a line of text at `scale` (without the white box around it).
pub fn text_height(scale: usize) -> usize {
    5 * scale
}

/// Black text on a white box (one font pixel of margin), top-left of the first glyph at
/// (`x`, `y`), each font pixel `scale`×`scale` pixels. Characters the font lacks are skipped.
pub fn draw_text(img: &mut RgbImage, x: i64, y: i64, text: &str, scale: usize) {
    let s = scale as i64;
    let glyphs: Vec<[u8; 5]> = text.chars().filter_map(glyph).collect();
    fill_rect(
        img,
        x - s,
        y - s,
        (glyphs.len() * 4 + 1) * scale,
        7 * scale,
        [255, 255, 255],
    );
    for (k, bits) in glyphs.iter().enumerate() {
        let x0 = x + (k as i64) * 4 * s;
        for (row, bits) in bits.iter().enumerate() {
            for col in 0..3 {
                if bits & (0b100 >> col) != 0 {
                    fill_rect(
                        img,
                        x0 + col * s,
                        y + row as i64 * s,
                        scale,
                        scale,
                        [0, 0, 0],
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn letters_and_digits_are_drawn_black_on_white() {
        let mut img = RgbImage::from_pixel(60, 12, Rgb([9, 9, 9]));
        draw_text(&mut img, 2, 2, "Ab 12", 1);
        let black = img.pixels().filter(|p| p.0 == [0, 0, 0]).count();
        let white = img.pixels().filter(|p| p.0 == [255, 255, 255]).count();
        assert!(black > 20, "{black} black pixels");
        assert!(white > 20, "{white} white pixels");
        assert_eq!(text_width("Ab 12", 2), (5 * 4 - 1) * 2);
        assert_eq!(text_width("é", 1), 0);
    }
}
