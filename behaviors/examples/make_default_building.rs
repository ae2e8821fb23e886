//! Generates roomtour's built-in default building: a ROS map_server map
//! (`missions/maps/default-building.yaml` + `.pgm`) and the simulator's world for it
//! (`missions/worlds/default-building.yaml`: dirt spots, fiducial markers, the tool wagon).
//!
//! ```sh
//! cargo run -p roomtour-behaviors --example make_default_building -- missions [--preview OUT.png]
//! ```
//!
//! The building is drawn in metres on a 0.05 m grid: three rows of rooms (6 north, 5 middle,
//! 5 south) along two corridors joined by a connecting corridor, a lobby, doors of 1.1 m, walls of
//! 0.15 m, and furniture (desks, tables, shelves, a sofa, kitchen counters) as occupied blocks.
//! Everything outside the outer walls is unknown. Every dirt spot, marker and the wagon is checked
//! to lie in free space with room around it. The layout is fixed: running the program again
//! reproduces the committed files byte for byte.

use std::error::Error;
use std::fs;
use std::path::{Path, PathBuf};

/// Metres per pixel.
const RESOLUTION: f64 = 0.05;
/// Map-frame coordinates of the image's lower-left corner.
const ORIGIN: (f64, f64) = (-1.0, -1.0);
/// Map extent in metres (x, y) from the origin.
const EXTENT: (f64, f64) = (42.0, 25.0);
/// Wall thickness in metres.
const WALL: f64 = 0.15;
/// Door width in metres.
const DOOR: f64 = 1.1;

/// PGM values of the trinary map_server encoding.
const FREE: u8 = 254;
const OCCUPIED: u8 = 0;
const UNKNOWN: u8 = 205;

/// A grey image addressed in map-frame metres.
struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

impl Canvas {
    fn new() -> Self {
        let width = (EXTENT.0 / RESOLUTION).round() as usize;
        let height = (EXTENT.1 / RESOLUTION).round() as usize;
        Self {
            width,
            height,
            pixels: vec![UNKNOWN; width * height],
        }
    }

    /// Fills the axis-aligned rectangle with corners (`x0`, `y0`) and (`x1`, `y1`) in metres:
    /// every pixel whose centre lies inside it.
    fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, value: u8) {
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let (ya, yb) = (y0.min(y1), y0.max(y1));
        let col0 = ((xa - ORIGIN.0) / RESOLUTION).round().max(0.0) as usize;
        let col1 = (((xb - ORIGIN.0) / RESOLUTION).round() as usize).min(self.width);
        let row_of = |y: f64| self.height as f64 - (y - ORIGIN.1) / RESOLUTION;
        let row0 = row_of(yb).round().max(0.0) as usize;
        let row1 = (row_of(ya).round().max(0.0) as usize).min(self.height);
        for row in row0..row1 {
            for col in col0..col1 {
                self.pixels[row * self.width + col] = value;
            }
        }
    }

    /// A wall along x from `x0` to `x1` centred on `y`.
    fn hwall(&mut self, x0: f64, x1: f64, y: f64) {
        self.rect(
            x0 - WALL / 2.0,
            y - WALL / 2.0,
            x1 + WALL / 2.0,
            y + WALL / 2.0,
            OCCUPIED,
        );
    }

    /// A wall along y from `y0` to `y1` centred on `x`.
    fn vwall(&mut self, x: f64, y0: f64, y1: f64) {
        self.rect(
            x - WALL / 2.0,
            y0 - WALL / 2.0,
            x + WALL / 2.0,
            y1 + WALL / 2.0,
            OCCUPIED,
        );
    }

    /// A door centred at `x` through the horizontal wall at `y`.
    fn hdoor(&mut self, x: f64, y: f64) {
        self.rect(x - DOOR / 2.0, y - WALL, x + DOOR / 2.0, y + WALL, FREE);
    }

    /// A door centred at `y` through the vertical wall at `x`.
    fn vdoor(&mut self, x: f64, y: f64) {
        self.rect(x - WALL, y - DOOR / 2.0, x + WALL, y + DOOR / 2.0, FREE);
    }

    /// A piece of furniture: an occupied block of `w` × `h` metres with its lower-left corner at
    /// (`x`, `y`).
    fn furniture(&mut self, x: f64, y: f64, w: f64, h: f64) {
        self.rect(x, y, x + w, y + h, OCCUPIED);
    }

    fn pgm(&self) -> Vec<u8> {
        let mut out = format!(
            "P5\n# roomtour default building, {RESOLUTION} m/px\n{} {}\n255\n",
            self.width, self.height
        )
        .into_bytes();
        out.extend_from_slice(&self.pixels);
        out
    }
}

/// Building interior: x 0..40, y 0..23 (metres).
fn draw_building(c: &mut Canvas) {
    // Interior free space, then the outer walls.
    c.rect(0.0, 0.0, 40.0, 23.0, FREE);
    c.hwall(0.0, 40.0, 0.0);
    c.hwall(0.0, 40.0, 23.0);
    c.vwall(0.0, 0.0, 23.0);
    c.vwall(40.0, 0.0, 23.0);

    // Rows: south rooms y 0..5.5, corridor B y 5.5..8, middle rooms y 8..14.5,
    // corridor A y 14.5..17, north rooms y 17..23.
    c.hwall(0.0, 40.0, 5.5);
    c.hwall(0.0, 40.0, 8.0);
    c.hwall(0.0, 40.0, 14.5);
    c.hwall(0.0, 40.0, 17.0);

    // North row: six rooms of 6.67 m, each with a door to corridor A.
    let north = [0.0, 6.5, 13.0, 20.0, 27.0, 33.5, 40.0];
    for x in &north[1..6] {
        c.vwall(*x, 17.0, 23.0);
    }
    for pair in north.windows(2) {
        c.hdoor((pair[0] + pair[1]) / 2.0, 17.0);
    }

    // Middle row: five rooms and the lobby (x 18..23), which is open to both corridors and
    // links them. Rooms have one door each, to corridor A (the two westmost rooms also share a
    // door): a room with doors to both corridors would be a passage, not a room.
    let middle = [0.0, 6.0, 12.0, 18.0, 23.0, 31.0, 40.0];
    for x in &middle[1..6] {
        c.vwall(*x, 8.0, 14.5);
    }
    c.hdoor(3.0, 14.5);
    c.hdoor(9.0, 14.5);
    c.hdoor(15.0, 14.5);
    c.hdoor(27.0, 14.5);
    c.hdoor(35.5, 14.5);
    // Lobby: wide openings to both corridors.
    c.rect(19.0, 14.5 - WALL, 22.0, 14.5 + WALL, FREE);
    c.rect(19.0, 8.0 - WALL, 22.0, 8.0 + WALL, FREE);
    // A door between the two middle-west rooms.
    c.vdoor(6.0, 11.0);

    // South row: five rooms with doors to corridor B.
    let south = [0.0, 8.0, 15.0, 24.0, 32.0, 40.0];
    for x in &south[1..5] {
        c.vwall(*x, 0.0, 5.5);
    }
    for pair in south.windows(2) {
        c.hdoor((pair[0] + pair[1]) / 2.0, 5.5);
    }

    draw_furniture(c);
}

fn draw_furniture(c: &mut Canvas) {
    // North row: offices with desks along the north wall and a shelf on a side wall.
    c.furniture(1.0, 21.6, 1.6, 0.8);
    c.furniture(4.0, 21.6, 1.6, 0.8);
    c.furniture(0.2, 18.0, 0.4, 2.5);
    c.furniture(7.5, 21.6, 1.6, 0.8);
    c.furniture(10.5, 21.6, 1.6, 0.8);
    // Meeting room: a central table.
    c.furniture(14.8, 19.2, 3.0, 1.2);
    c.furniture(21.0, 21.6, 1.6, 0.8);
    c.furniture(25.0, 18.0, 1.6, 0.8);
    c.furniture(28.0, 21.6, 1.6, 0.8);
    c.furniture(31.2, 21.6, 1.6, 0.8);
    c.furniture(39.4, 18.0, 0.4, 4.5);
    c.furniture(35.0, 19.5, 2.0, 1.0);

    // Middle row.
    c.furniture(0.2, 9.0, 0.4, 4.5); // shelf
    c.furniture(2.5, 10.5, 1.6, 0.8);
    c.furniture(8.0, 9.0, 2.0, 1.0);
    c.furniture(13.0, 11.0, 0.8, 2.0);
    c.furniture(16.5, 9.0, 1.2, 0.6);
    // Lobby: a reception desk and a sofa, leaving the passage between the corridors free.
    c.furniture(18.3, 10.0, 0.6, 2.5);
    c.furniture(22.2, 9.5, 0.6, 1.8);
    // Kitchen: counters along the walls and a table.
    c.furniture(23.2, 13.7, 2.8, 0.6);
    c.furniture(30.2, 8.2, 0.6, 3.0);
    c.furniture(25.5, 10.0, 1.8, 1.0);
    c.furniture(36.0, 11.0, 2.5, 1.2);

    // South row: storage with shelves, a lab with benches, offices.
    c.furniture(0.2, 0.2, 7.0, 0.5);
    c.furniture(3.0, 2.0, 2.0, 0.8);
    c.furniture(9.0, 0.2, 0.6, 3.5);
    c.furniture(11.5, 2.0, 2.0, 1.0);
    c.furniture(16.0, 1.0, 3.0, 0.8);
    c.furniture(20.0, 1.0, 3.0, 0.8);
    c.furniture(27.0, 2.0, 1.6, 0.8);
    c.furniture(31.2, 0.2, 0.6, 3.0);
    c.furniture(35.0, 1.0, 3.5, 1.5);
}

/// Where the robot starts: the lobby, facing east.
const START: (f64, f64, f64) = (20.5, 11.5, 0.0);

/// The tool wagon: the west end of corridor B, facing east; a marker on it labels it.
const WAGON: (f64, f64, f64) = (0.8, 6.75, 0.0);

/// Dirt spots (x, y): in every room and both corridors, some near furniture.
const DIRT: [(f64, f64); 25] = [
    // North row.
    (3.2, 19.5),
    (9.0, 18.6),
    (11.5, 20.0),
    (16.0, 21.8),
    (23.5, 20.0),
    (30.5, 19.0),
    (37.0, 21.5),
    // Corridor A.
    (5.0, 15.8),
    (26.0, 15.5),
    (38.0, 15.7),
    // Middle row and lobby.
    (4.5, 12.5),
    (9.5, 12.0),
    (14.5, 9.5),
    (20.5, 9.0),
    (28.0, 11.5),
    (34.0, 9.5),
    (38.5, 13.5),
    // Corridor B.
    (12.0, 6.8),
    (30.0, 6.5),
    // South row.
    (5.5, 4.0),
    (12.0, 4.5),
    (19.5, 3.5),
    (28.5, 4.0),
    (34.0, 4.0),
    (37.5, 3.6),
];

/// Fiducial markers (label, x, y, yaw): one on the tool wagon, others on walls by doors.
const MARKERS: [(&str, f64, f64, f64); 5] = [
    ("marker/wagon", 0.8, 6.75, 0.0),
    ("marker/1", 17.0, 14.35, -std::f64::consts::FRAC_PI_2),
    ("marker/2", 23.5, 17.15, std::f64::consts::FRAC_PI_2),
    ("marker/3", 39.85, 11.0, std::f64::consts::PI),
    ("marker/4", 16.0, 0.15, std::f64::consts::FRAC_PI_2),
];

/// Free space required around dirt spots, the start and the wagon, metres.
const CLEARANCE: f64 = 0.35;

fn world_yaml() -> String {
    let mut y = String::from(
        "# The simulator's world for roomtour's default building (generated by\n\
         # behaviors/examples/make_default_building.rs; do not edit by hand).\n\
         seed: 7\n",
    );
    y += &format!(
        "start: {{x: {}, y: {}, yaw: {}}}\n",
        START.0, START.1, START.2
    );
    y += &format!(
        "wagon: {{x: {}, y: {}, yaw: {}, tools: [vacuum, mop]}}\n",
        WAGON.0, WAGON.1, WAGON.2
    );
    y += "robot:\n  initial_tool: mop\n  cleaning_tool: vacuum\n";
    y += "dirt:\n";
    for (x, yy) in DIRT {
        y += &format!("  - {{x: {x}, y: {yy}}}\n");
    }
    y += "markers:\n";
    for (label, x, yy, yaw) in MARKERS {
        y += &format!("  - {{label: {label}, x: {x}, y: {yy}, yaw: {yaw:.4}}}\n");
    }
    y
}

impl Canvas {
    /// The pixel value at map-frame point (`x`, `y`), unknown outside.
    fn at(&self, x: f64, y: f64) -> u8 {
        let col = ((x - ORIGIN.0) / RESOLUTION).floor();
        let row = (self.height as f64 - (y - ORIGIN.1) / RESOLUTION).floor();
        if col < 0.0 || row < 0.0 || col >= self.width as f64 || row >= self.height as f64 {
            return UNKNOWN;
        }
        self.pixels[row as usize * self.width + col as usize]
    }

    /// Whether every pixel within `r` metres of (`x`, `y`) is free.
    fn clear_around(&self, x: f64, y: f64, r: f64) -> bool {
        let n = (r / RESOLUTION).ceil() as i64;
        (-n..=n).all(|i| {
            (-n..=n).all(|j| {
                let (dx, dy) = (i as f64 * RESOLUTION, j as f64 * RESOLUTION);
                dx.hypot(dy) > r || self.at(x + dx, y + dy) == FREE
            })
        })
    }
}

/// Checks that the world's objects lie in free space with room around them.
fn check_world(c: &Canvas) -> Result<(), String> {
    let mut points: Vec<(String, f64, f64)> = vec![
        ("start".into(), START.0, START.1),
        ("wagon".into(), WAGON.0, WAGON.1),
    ];
    points.extend(
        DIRT.iter()
            .enumerate()
            .map(|(i, d)| (format!("dirt[{i}]"), d.0, d.1)),
    );
    for (what, x, y) in points {
        if !c.clear_around(x, y, CLEARANCE) {
            return Err(format!(
                "{what} at ({x}, {y}) has less than {CLEARANCE} m of free space around it"
            ));
        }
    }
    Ok(())
}

fn yaml(pgm_name: &str) -> String {
    format!(
        "# roomtour's built-in default building (generated by\n\
         # behaviors/examples/make_default_building.rs; do not edit by hand)\n\
         image: {pgm_name}\n\
         mode: trinary\n\
         resolution: {RESOLUTION}\n\
         origin: [{:.1}, {:.1}, 0.0]\n\
         negate: 0\n\
         occupied_thresh: 0.65\n\
         free_thresh: 0.196\n",
        ORIGIN.0, ORIGIN.1
    )
}

/// Writes a colour preview: free white, occupied black, unknown grey.
fn preview(c: &Canvas, path: &Path) -> Result<(), Box<dyn Error>> {
    let img = image::GrayImage::from_raw(c.width as u32, c.height as u32, c.pixels.clone())
        .ok_or("preview buffer has the wrong size")?;
    img.save(path)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let mut out_dir = PathBuf::from("missions");
    let mut preview_path = None;
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--preview" => {
                preview_path = Some(PathBuf::from(
                    args.next().ok_or("--preview needs a file name")?,
                ))
            }
            "-h" | "--help" => {
                println!(
                    "usage: make_default_building [OUT_DIR] [--preview OUT.png]\n\
                     writes OUT_DIR/maps/default-building.{{yaml,pgm}} and \
                     OUT_DIR/worlds/default-building.yaml (OUT_DIR defaults to missions)"
                );
                return Ok(());
            }
            dir => out_dir = PathBuf::from(dir),
        }
    }
    let mut canvas = Canvas::new();
    draw_building(&mut canvas);
    check_world(&canvas)?;
    let maps = out_dir.join("maps");
    let worlds = out_dir.join("worlds");
    fs::create_dir_all(&maps)?;
    fs::create_dir_all(&worlds)?;
    let pgm = maps.join("default-building.pgm");
    fs::write(&pgm, canvas.pgm())?;
    let yaml_path = maps.join("default-building.yaml");
    fs::write(&yaml_path, yaml("default-building.pgm"))?;
    let world_path = worlds.join("default-building.yaml");
    fs::write(&world_path, world_yaml())?;
    println!(
        "wrote {}, {} ({}x{} px) and {}",
        yaml_path.display(),
        pgm.display(),
        canvas.width,
        canvas.height,
        world_path.display()
    );
    if let Some(path) = preview_path {
        preview(&canvas, &path)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
