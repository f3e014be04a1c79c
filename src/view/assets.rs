//! The viewer's web files, embedded at build time from `web/` (three.js 0.187.0 vendored under
//! `web/vendor/three-0.187.0/`, MIT, unmodified copies of the npm package's files).

/// One embedded file: its URL path, MIME type and bytes.
#[derive(Debug, Clone, Copy)]
pub struct Asset {
    /// URL path, from `/`.
    pub path: &'static str,
    /// `Content-Type`.
    pub mime: &'static str,
    /// The file.
    pub bytes: &'static [u8],
}

macro_rules! asset {
    ($url:literal, $mime:expr, $file:literal) => {
        Asset { path: $url, mime: $mime, bytes: include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/web/", $file)) }
    };
}

const JS: &str = "text/javascript; charset=utf-8";

/// Every embedded file.
pub const ASSETS: &[Asset] = &[
    asset!("/", "text/html; charset=utf-8", "index.html"),
    asset!("/viewer.js", "text/javascript; charset=utf-8", "viewer.js"),
    asset!("/vendor/three-0.187.0/LICENSE", "text/plain; charset=utf-8", "vendor/three-0.187.0/LICENSE"),
    asset!("/vendor/three-0.187.0/build/three.module.js", JS, "vendor/three-0.187.0/build/three.module.js"),
    asset!("/vendor/three-0.187.0/build/three.core.js", JS, "vendor/three-0.187.0/build/three.core.js"),
    asset!(
        "/vendor/three-0.187.0/addons/loaders/GLTFLoader.js",
        JS,
        "vendor/three-0.187.0/addons/loaders/GLTFLoader.js"
    ),
    asset!(
        "/vendor/three-0.187.0/addons/utils/BufferGeometryUtils.js",
        JS,
        "vendor/three-0.187.0/addons/utils/BufferGeometryUtils.js"
    ),
    asset!(
        "/vendor/three-0.187.0/addons/utils/SkeletonUtils.js",
        JS,
        "vendor/three-0.187.0/addons/utils/SkeletonUtils.js"
    ),
    asset!("/vendor/three-0.187.0/addons/webxr/VRButton.js", JS, "vendor/three-0.187.0/addons/webxr/VRButton.js"),
];

/// The embedded file at URL path `path` (`/index.html` is `/`).
pub fn find(path: &str) -> Option<&'static Asset> {
    let path = if path == "/index.html" { "/" } else { path };
    ASSETS.iter().find(|a| a.path == path)
}

/// `Content-Type` of an output file, by extension.
pub fn mime_of(name: &str) -> &'static str {
    let ext = name.rsplit('.').next().unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "png" => "image/png",
        "jpg" | "jpeg" => "image/jpeg",
        "glb" => "model/gltf-binary",
        "json" => "application/json",
        "html" => "text/html; charset=utf-8",
        "txt" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_and_every_module_it_imports_are_embedded() {
        let page = std::str::from_utf8(find("/").unwrap().bytes).unwrap();
        assert!(page.contains("/vendor/three-0.187.0/build/three.module.js"), "importmap");
        // three.module.js imports ./three.core.js; the addons import each other relatively.
        for a in ASSETS.iter().filter(|a| a.path.ends_with(".js")) {
            let text = std::str::from_utf8(a.bytes).unwrap();
            for line in text.lines().filter(|l| l.starts_with("import") || l.starts_with("} from")) {
                let Some(spec) = line.split(['\'', '"']).nth(1) else { continue };
                if spec == "three" || spec.starts_with("three/addons/") {
                    continue;
                }
                let base = &a.path[..a.path.rfind('/').unwrap()];
                let mut parts: Vec<&str> = base.split('/').collect();
                for seg in spec.split('/') {
                    match seg {
                        "." => {}
                        ".." => {
                            parts.pop();
                        }
                        s => parts.push(s),
                    }
                }
                let target = parts.join("/");
                assert!(find(&target).is_some(), "{} imports {spec} ({target}), not embedded", a.path);
            }
        }
    }
}
