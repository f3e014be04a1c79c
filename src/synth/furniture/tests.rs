//! Loader tests on a tiny hand-made library written to a temporary folder (the fetched assets
//! are not needed; `real_library_report` measures them when `CYLSTEREO_SYNTH_ASSETS` is set).

use super::*;
use std::fs;

/// A wedge in Sweet Home 3D's frame (Y up, front +Z), in arbitrary units: x ∈ [2, 6],
/// y ∈ [1, 3], z ∈ [−1, 0], and a glass triangle reaching back to z = −2. The apex
/// (x = 6, y = 3, z = 0) is the top-right-front corner.
const WEDGE_OBJ: &str = "\
# wedge
mtllib wedge.mtl
v 2 1 -1
v 6 1 -1
v 6 1 0
v 2 1 0
v 6 3 0
v 6 1 -2
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vt 1 1
usemtl wood
f 1/1 2/2 3/3 4/4
f 2/2 5/5 3/3
usemtl glass
f 1/1 2/2 6/1
";

const WEDGE_MTL: &str = "\
newmtl wood
Kd 0.64 0.64 0.64
map_Kd tex.png
newmtl glass
Kd 0.2 0.3 0.4
d 0.2
";

/// A quad with a plain colour and a texture named in another case, to the same file.
const QUAD_OBJ: &str = "\
mtllib quad.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
usemtl a
f 1/1 2/2 3/3
usemtl b
f 1/1 3/3 4/4
";

const QUAD_MTL: &str = "\
newmtl a
Kd 1 0.5 0
newmtl b
Kd 0.5 0.5 0.5
map_Kd -s 1 1 1 C:\\Users\\someone\\TEX.PNG
";

fn catalog() -> String {
    [
        "# test catalogue",
        "id=Test#lib",
        "license=Some licence",
        "",
        "id#1=Test#wedge",
        "name#1=Test \\",
        "     wedge",
        "category#1=Living room",
        "tags#1=Seat, Chair",
        "model#1=/test/wedge.obj",
        "width#1=80",
        "depth#1=50",
        "height#1=120.0",
        "elevation#1=10",
        "creator#1=Caf\\u00e9 \\: author",
        "",
        "name#2=Quad",
        "category#2=Miscellaneous",
        "model#2=/test/quad.obj",
        "width#2=100",
        "depth#2=2",
        "height#2=60",
        "",
        "name#3=Broken",
        "category#3=Miscellaneous",
        "model#3=/test/broken.obj",
        "width#3=10",
        "depth#3=10",
        "height#3=10",
        "",
        "name#4=No width",
        "model#4=/test/quad.obj",
        "depth#4=10",
        "height#4=10",
        "",
        "name#5=Rotated wedge",
        "category#5=Exterior",
        "tags#5=Tree",
        "model#5=/test/wedge.obj",
        "width#5=40",
        "depth#5=30",
        "height#5=20",
        "modelRotation#5=1 0 0 0 0 1 0 -1 0",
        "doorOrWindow#5=true",
        "",
    ]
    .join("\n")
}

/// Writes the test library (`Test`) under a fresh assets folder.
fn write_assets() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("furniture/Test");
    fs::create_dir_all(lib.join("test")).unwrap();
    fs::write(lib.join(CATALOG_FILE), catalog()).unwrap();
    fs::write(lib.join("test/wedge.obj"), WEDGE_OBJ).unwrap();
    fs::write(lib.join("test/wedge.mtl"), WEDGE_MTL).unwrap();
    fs::write(lib.join("test/quad.obj"), QUAD_OBJ).unwrap();
    fs::write(lib.join("test/quad.mtl"), QUAD_MTL).unwrap();
    fs::write(lib.join("test/broken.obj"), "v 0 0 0\nv 1 0 0\nv zero 1 0\nf 1 2 3\n").unwrap();
    // 4×4 RGBA: the right half transparent, so it is a cut-out.
    let png = image::RgbaImage::from_fn(4, 4, |x, y| {
        image::Rgba([60 * x as u8, 60 * y as u8, 200, if x < 2 { 255 } else { 0 }])
    });
    png.save(lib.join("test/tex.png")).unwrap();
    dir
}

fn bounds_close(mesh: &TriMesh, lo: DVec3, hi: DVec3) {
    let (l, h) = mesh.bounds();
    let close = (l - lo).abs().max_element() < 1e-9 && (h - hi).abs().max_element() < 1e-9;
    assert!(close, "bounds {l} {h}, want {lo} {hi}");
}

#[test]
fn catalogue_entries_are_parsed_with_continuations_escapes_and_centimetres() {
    let dir = write_assets();
    let (entries, skipped) = read_catalogs(dir.path()).unwrap();
    assert_eq!(entries.len(), 4, "{entries:?}");
    let e = &entries[0];
    assert_eq!(e.name, "Test wedge");
    assert_eq!(e.library, "Test");
    assert_eq!(e.licence, "Some licence", "a library not from Debian's package keeps its own licence line");
    assert_eq!(e.tags, ["Seat", "Chair"]);
    assert_eq!(e.creator.as_deref(), Some("Café : author"));
    assert_eq!((e.width_m, e.depth_m, e.height_m, e.elevation_m), (0.8, 0.5, 1.2, 0.1));
    assert!(e.obj.ends_with("furniture/Test/test/wedge.obj"));
    assert_eq!(entries[3].model_rotation, Some([1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0]));
    assert!(entries[3].door_or_window && !e.door_or_window);
    assert_eq!(skipped.len(), 1);
    let msg = skipped[0].error.to_string();
    assert!(msg.contains(CATALOG_FILE) && msg.contains("#4") && msg.contains("width"), "{msg}");
    assert_eq!(licence_of("BlendSwap-CC-0"), Some("CC0-1.0"));
    assert_eq!(licence_of("Scopia"), Some("CC-BY-3.0"));
}

#[test]
fn models_are_sized_to_the_catalogue_in_metres_base_at_zero_y_down_front_plus_z() {
    let dir = write_assets();
    let mut textures = TextureLibrary::default();
    let lib = FurnitureLibrary::load(dir.path(), &mut textures).unwrap();
    let names: Vec<&str> = lib.items.iter().map(|i| i.entry.name.as_str()).collect();
    assert_eq!(names, ["Test wedge", "Quad", "Rotated wedge"]);

    let wedge = &lib.items[0];
    // Sized with the glass: 0.8 × 1.2 × 0.5 m over z ∈ [−2, 0], so without it the mesh keeps
    // the front half in Z; base at Y = 0, up is −Y.
    bounds_close(&wedge.mesh, DVec3::new(-0.4, -1.2, 0.0), DVec3::new(0.4, 0.0, 0.25));
    // The glass triangle is gone: the quad (2 triangles) and the side triangle remain.
    assert_eq!(wedge.mesh.triangles.len(), 3);
    assert_eq!(wedge.mesh.materials.len(), 1);
    // The apex (top, SH3D +X, front): up is −Y, SH3D +X becomes −X (half turn about Z),
    // the front stays +Z.
    let apex = DVec3::new(-0.4, -1.2, 0.25);
    assert!(wedge.mesh.triangles.iter().any(|t| t.p.iter().any(|p| (*p - apex).length() < 1e-9)));
    // Winding is kept: the bottom quad's normal (SH3D: 1→2→3 turns towards −Y, down) points
    // down in the synth frame too, +Y.
    let bottom = wedge.mesh.triangles.iter().find(|t| t.p.iter().all(|p| p.y.abs() < 1e-9)).unwrap();
    let n = (bottom.p[1] - bottom.p[0]).cross(bottom.p[2] - bottom.p[0]);
    assert!(n.y > 0.0, "{n}");
    // Texture coordinates flip v (OBJ's origin is bottom-left, textures are row-major from the top).
    assert!(bottom.uv.iter().any(|uv| (*uv - DVec2::new(0.0, 1.0)).length() < 1e-9));
    // Textured: Kd 0.64 grey is normalised away.
    assert_eq!(wedge.mesh.materials[0].color, [1.0; 3]);
    assert!(wedge.cutout, "the texture's right half is transparent");
    assert_eq!(wedge.class, FurnitureClass::Chair);

    // A rotated model is sized after the rotation: R·(x, y, z) = (x, z, −y) spans
    // [2, 6] × [−2, 0] × [−3, −1] with the glass, [2, 6] × [−1, 0] × [−3, −1] without, so the
    // opaque part is the upper half (Y ∈ [−0.2, −0.1] of the 0.2 m height).
    let rotated = &lib.items[2];
    bounds_close(&rotated.mesh, DVec3::new(-0.2, -0.2, -0.15), DVec3::new(0.2, -0.1, 0.15));
    assert_eq!(rotated.class, FurnitureClass::Tree);

    // A flat model (zero extent in Z) keeps zero depth.
    bounds_close(&lib.items[1].mesh, DVec3::new(-0.5, -0.6, 0.0), DVec3::new(0.5, 0.0, 0.0));
}

#[test]
fn textures_are_loaded_once_and_colours_are_linear() {
    let dir = write_assets();
    let mut textures = TextureLibrary::default();
    textures.push(Texture::from_srgb8("already there", 1, 1, &[0, 0, 0]));
    let lib = FurnitureLibrary::load(dir.path(), &mut textures).unwrap();
    // wedge.mtl's tex.png and quad.mtl's C:\…\TEX.PNG are the same file.
    assert_eq!(lib.textures_added, 1);
    assert_eq!(textures.textures.len(), 2);
    assert_eq!(textures.textures[1].name, "furniture/Test/test/tex.png");
    let quad = &lib.items[1].mesh;
    let tex: Vec<Option<u32>> = quad.materials.iter().map(|m| m.texture).collect();
    assert_eq!(tex, [None, Some(1)]);
    assert_eq!(lib.items[0].mesh.materials[0].texture, Some(1));
    // Kd (1, 0.5, 0) read as sRGB.
    let c = quad.materials[0].color;
    assert!((c[0] - 1.0).abs() < 1e-6 && (c[1] - 0.214).abs() < 1e-3 && c[2] == 0.0, "{c:?}");
    assert!(lib.warnings.is_empty(), "{:?}", lib.warnings);
}

#[test]
fn loading_is_deterministic() {
    let dir = write_assets();
    let (mut t1, mut t2) = (TextureLibrary::default(), TextureLibrary::default());
    let a = FurnitureLibrary::load(dir.path(), &mut t1).unwrap();
    let b = FurnitureLibrary::load(dir.path(), &mut t2).unwrap();
    assert_eq!(t1, t2);
    for (x, y) in a.items.iter().zip(&b.items) {
        assert_eq!(x.mesh.triangles, y.mesh.triangles);
        assert_eq!(x.mesh.materials, y.mesh.materials);
    }
}

#[test]
fn a_corrupt_obj_is_skipped_naming_the_file() {
    let dir = write_assets();
    let mut textures = TextureLibrary::default();
    let lib = FurnitureLibrary::load(dir.path(), &mut textures).unwrap();
    let broken: Vec<&SkippedModel> = lib.skipped.iter().filter(|s| s.name == "Broken").collect();
    assert_eq!(broken.len(), 1);
    assert!(matches!(broken[0].error, FurnitureError::Obj { .. }));
    let msg = broken[0].error.to_string();
    assert!(msg.contains("broken.obj") && msg.contains("cannot read OBJ"), "{msg}");
    // The entry without a width is skipped too; everything else loads.
    assert_eq!(lib.skipped.len(), 2);
    assert_eq!(lib.items.len(), 3);
}

#[test]
fn filters_and_limits_select_models() {
    let dir = write_assets();
    let mut textures = TextureLibrary::default();
    let lib = FurnitureLibrary::load_filtered(dir.path(), &mut textures, |e| e.category == "Miscellaneous").unwrap();
    assert_eq!(lib.items.len(), 1);
    assert_eq!(lib.by_category("miscellaneous").len(), 1);
    assert_eq!(lib.by_class(FurnitureClass::Other).len(), 1);
    assert_eq!(lib.class_counts().get(&FurnitureClass::Other), Some(&1));
    // The quad's texture only: nothing is read for filtered-out models.
    assert_eq!(textures.textures.len(), 1);

    let mut textures = TextureLibrary::default();
    let options = FurnitureOptions { max_triangles: 2, ..FurnitureOptions::default() };
    let lib = FurnitureLibrary::load_with(dir.path(), &mut textures, &options, |e| e.name.contains("wedge")).unwrap();
    assert!(lib.items.is_empty());
    assert_eq!(lib.skipped.len(), 3, "two wedges over the limit and the entry without a width");
    let msg = lib.skipped[1].error.to_string();
    assert!(msg.contains("wedge.obj") && msg.contains("4 triangles") && msg.contains("limit of 2"), "{msg}");
}

#[test]
fn a_missing_assets_folder_says_how_to_fetch_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut textures = TextureLibrary::default();
    let e = FurnitureLibrary::load(&dir.path().join("nowhere"), &mut textures).unwrap_err();
    assert!(matches!(e, FurnitureError::MissingAssets { .. }));
    let msg = e.to_string();
    assert!(msg.contains("nowhere") && msg.contains("scripts/fetch-synth-assets.sh"), "{msg}");
    // An existing folder without catalogues is the same error.
    fs::create_dir_all(dir.path().join("furniture/Empty")).unwrap();
    assert!(matches!(FurnitureLibrary::load(dir.path(), &mut textures), Err(FurnitureError::MissingAssets { .. })));
}

#[test]
fn a_missing_texture_is_a_warning_and_the_material_keeps_its_colour() {
    let dir = write_assets();
    fs::remove_file(dir.path().join("furniture/Test/test/tex.png")).unwrap();
    let mut textures = TextureLibrary::default();
    let lib = FurnitureLibrary::load_filtered(dir.path(), &mut textures, |e| e.index == 1).unwrap();
    assert_eq!(lib.items.len(), 1);
    let m = lib.items[0].mesh.materials[0];
    assert_eq!(m.texture, None);
    assert!((m.color[0] - f64::from(srgb_to_linear(0.64))).abs() < 1e-9);
    assert_eq!(lib.warnings.len(), 1);
    let msg = lib.warnings[0].to_string();
    assert!(msg.contains("wedge.mtl") && msg.contains("tex.png"), "{msg}");
}

/// Loads the real libraries when `CYLSTEREO_SYNTH_ASSETS` names the fetched folder, and prints
/// counts per class, skipped models, time and memory (`cargo test --release --lib
/// real_library_report -- --nocapture`).
#[test]
fn real_library_report() {
    let Some(dir) = std::env::var_os("CYLSTEREO_SYNTH_ASSETS") else { return };
    let dir = PathBuf::from(dir);
    let rss = || {
        let status = fs::read_to_string("/proc/self/status").unwrap_or_default();
        let field = |k: &str| {
            status.lines().find(|l| l.starts_with(k)).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        };
        (field("VmRSS:").unwrap_or(0.0) / 1024.0, field("VmHWM:").unwrap_or(0.0) / 1024.0)
    };
    let (before, _) = rss();
    let start = std::time::Instant::now();
    let mut textures = TextureLibrary::default();
    let mut options = FurnitureOptions::default();
    if let Some(n) = std::env::var("CYLSTEREO_SYNTH_MAX_TRIANGLES").ok().and_then(|v| v.parse().ok()) {
        options.max_triangles = n;
    }
    let category = std::env::var("CYLSTEREO_SYNTH_CATEGORY").ok();
    let keep = |e: &CatalogEntry| category.as_ref().is_none_or(|c| e.category.eq_ignore_ascii_case(c));
    let lib = FurnitureLibrary::load_with(&dir, &mut textures, &options, keep).unwrap();
    let secs = start.elapsed().as_secs_f64();
    let (after, peak) = rss();
    let texels: usize = textures.textures.iter().map(|t| (t.size().0 * t.size().1) as usize).sum();
    println!(
        "loaded {} models ({} triangles), {} textures ({:.1} Mtexels) in {secs:.1} s on {} threads; \
         RSS {before:.0} → {after:.0} MB, peak {peak:.0} MB",
        lib.items.len(),
        lib.triangles(),
        textures.textures.len(),
        texels as f64 / 1e6,
        rayon::current_num_threads()
    );
    for (class, n) in lib.class_counts() {
        let cut = lib.by_class(class).iter().filter(|i| i.cutout).count();
        println!("  {class:?}: {n} ({cut} with cut-out textures)");
    }
    let mut per_library: BTreeMap<&str, (usize, &str)> = BTreeMap::new();
    for i in &lib.items {
        let e = per_library.entry(&i.entry.library).or_insert((0, &i.entry.licence));
        e.0 += 1;
    }
    println!("per library: {per_library:?}");
    println!("skipped {}:", lib.skipped.len());
    for s in &lib.skipped {
        println!("  {} / {}: {}", s.library, s.name, s.error);
    }
    println!("warnings {}:", lib.warnings.len());
    for w in lib.warnings.iter().take(40) {
        println!("  {w}");
    }
    // Front faces +Z: the tall part of a sofa, bed or chair (backrest, headboard) is at its back.
    let (mut back, mut seats) = (0, 0);
    let seat =
        |i: &&FurnitureItem| matches!(i.class, FurnitureClass::Sofa | FurnitureClass::Bed | FurnitureClass::Chair);
    for i in lib.items.iter().filter(seat) {
        let (lo, _) = i.mesh.bounds();
        let top: Vec<f64> =
            i.mesh.triangles.iter().flat_map(|t| t.p).filter(|p| p.y < 0.8 * lo.y).map(|p| p.z).collect();
        if !top.is_empty() {
            seats += 1;
            back += usize::from(top.iter().sum::<f64>() / (top.len() as f64) < 0.0);
        }
    }
    println!("seats and beds whose top fifth lies behind the centre (front +Z): {back} of {seats}");
    if std::env::var_os("CYLSTEREO_SYNTH_LIST").is_some() {
        for i in &lib.items {
            println!("  {:?} | {} | {} | {}", i.class, i.entry.category, i.entry.name, i.entry.tags.join(", "));
        }
    }
    if category.is_none() {
        assert!(lib.items.len() > 700, "most of the ~820 models load");
    }
}
