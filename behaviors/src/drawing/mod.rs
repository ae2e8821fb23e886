//! What the pictures share (the segmentation picture, `roomtour plan`'s and the mission
//! run's): the bitmap font, room colours and room labels.

pub mod font;
mod rooms;

pub use rooms::{draw_room_label, label_scale, room_colour};
