//! The page's files, compiled into the binary. Only these names are served: nothing is read
//! from the file system at run time, so no path can reach outside them.

/// One built-in file.
#[derive(Debug, Clone, Copy)]
pub struct Asset {
    /// Its MIME type.
    pub content_type: &'static str,
    /// Its bytes.
    pub body: &'static [u8],
}

const ASSETS: &[(&str, Asset)] = &[
    (
        "index.html",
        Asset {
            content_type: "text/html; charset=utf-8",
            body: include_bytes!("assets/index.html"),
        },
    ),
    (
        "style.css",
        Asset {
            content_type: "text/css; charset=utf-8",
            body: include_bytes!("assets/style.css"),
        },
    ),
    (
        "app.js",
        Asset {
            content_type: "text/javascript; charset=utf-8",
            body: include_bytes!("assets/app.js"),
        },
    ),
    (
        "graph.js",
        Asset {
            content_type: "text/javascript; charset=utf-8",
            body: include_bytes!("assets/graph.js"),
        },
    ),
    (
        "map.js",
        Asset {
            content_type: "text/javascript; charset=utf-8",
            body: include_bytes!("assets/map.js"),
        },
    ),
];

/// The built-in file called `name` (a bare file name, exactly as listed).
pub fn get(name: &str) -> Option<Asset> {
    ASSETS.iter().find(|(n, _)| *n == name).map(|(_, a)| *a)
}

/// The names of all built-in files.
pub fn names() -> impl Iterator<Item = &'static str> {
    ASSETS.iter().map(|(n, _)| *n)
}
