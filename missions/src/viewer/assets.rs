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

/// One entry of [`ASSETS`]: the file `assets/$name`, served as `$content_type`.
macro_rules! asset {
    ($name:literal, $content_type:literal) => {
        (
            $name,
            Asset {
                content_type: $content_type,
                body: include_bytes!(concat!("assets/", $name)),
            },
        )
    };
}

const ASSETS: &[(&str, Asset)] = &[
    asset!("index.html", "text/html; charset=utf-8"),
    asset!("style.css", "text/css; charset=utf-8"),
    asset!("app.js", "text/javascript; charset=utf-8"),
    asset!("graph.js", "text/javascript; charset=utf-8"),
    asset!("map.js", "text/javascript; charset=utf-8"),
];

/// The built-in file called `name` (a bare file name, exactly as listed).
pub fn get(name: &str) -> Option<Asset> {
    ASSETS.iter().find(|(n, _)| *n == name).map(|(_, a)| *a)
}

/// The names of all built-in files.
pub fn names() -> impl Iterator<Item = &'static str> {
    ASSETS.iter().map(|(n, _)| *n)
}
