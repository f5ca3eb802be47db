//! The page, built into the binary: no network and no files needed at run time.
//!
//! `three.module.js` is three.js 0.187.0 from the npm registry (the library,
//! OrbitControls, RoundedBoxGeometry, OBJLoader and STLLoader), bundled and minified by
//! esbuild with `assets/vendor-three.sh`; MIT License, in `assets/three-LICENSE.txt`.

/// The page.
pub const INDEX_HTML: &str = include_str!("../assets/index.html");
/// The page's script: the scene, the timeline, polling while live.
pub const VIEWER_JS: &str = include_str!("../assets/viewer.js");
/// three.js, vendored.
pub const THREE_JS: &str = include_str!("../assets/three.module.js");
/// three.js's licence.
pub const THREE_LICENSE: &str = include_str!("../assets/three-LICENSE.txt");
