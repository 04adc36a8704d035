//! Wrapped decals exported through the command line on surfaces whose geodesics are known: a
//! cylinder (the unrolled strip), a frustum (its development) and a UV sphere (the sphere's own
//! log map, within what its facets allow). Every mesh has its UV seam split; the exported map is
//! read back and each covered texel's (r, s) measured against the closed form at its surface
//! point.

use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

use glam::{DVec2, DVec3};
use isodecal::assets_gen::glb_writer::{MaterialData, MeshData, glb};
use isodecal::assets_gen::pictures::{decal_grid, png_bytes};

const TEXELS: u32 = 1024;

/// A surface of revolution about y, `around` facets by `along` rings, radius and height per
/// ring parameter, UV = (u, v) with the seam's vertices duplicated.
fn revolved(around: usize, along: usize, ring: impl Fn(f64) -> (f64, f64)) -> MeshData {
    let mut m = MeshData {
        name: "surface".into(),
        material: 0,
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        tangents: Vec::new(),
        indices: Vec::new(),
    };
    for j in 0..=along {
        let v = j as f64 / along as f64;
        let (r, y) = ring(v);
        for i in 0..=around {
            let u = i as f64 / around as f64;
            // The seam's two columns at the very same points (sin 2π is not 0 in floats).
            let phi = 2.0 * PI * (i % around) as f64 / around as f64;
            m.positions
                .push([(r * phi.sin()) as f32, y as f32, (r * phi.cos()) as f32]);
            m.normals.push([phi.sin() as f32, 0.0, phi.cos() as f32]);
            m.uvs.push([u as f32, v as f32]);
        }
    }
    let row = around as u32 + 1;
    for j in 0..along as u32 {
        for i in 0..around as u32 {
            let a = j * row + i;
            m.indices
                .extend([a, a + 1, a + row, a + 1, a + row + 1, a + row]);
        }
    }
    m
}

/// Every texel centre the mesh covers, with its surface point.
fn texel_points(m: &MeshData) -> Vec<(usize, DVec3)> {
    let mut out = Vec::new();
    let size = f64::from(TEXELS);
    for t in m.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| DVec3::from_array(m.positions[t[k] as usize].map(f64::from)));
        let uv = [0, 1, 2].map(|k| {
            let [u, v] = m.uvs[t[k] as usize].map(f64::from);
            DVec2::new(u, v) * size
        });
        let area = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        let lo = uv[0].min(uv[1]).min(uv[2]);
        let hi = uv[0].max(uv[1]).max(uv[2]);
        for j in (lo.y - 0.5).ceil().max(0.0) as u32..=((hi.y - 0.5).floor() as u32).min(TEXELS - 1)
        {
            for i in
                (lo.x - 0.5).ceil().max(0.0) as u32..=((hi.x - 0.5).floor() as u32).min(TEXELS - 1)
            {
                let c = DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5);
                let a = (uv[1] - c).perp_dot(uv[2] - c) / area;
                let b = (uv[2] - c).perp_dot(uv[0] - c) / area;
                let g = 1.0 - a - b;
                if a >= 0.0 && b >= 0.0 && g >= 0.0 {
                    out.push(((j * TEXELS + i) as usize, p[0] * a + p[1] * b + p[2] * g));
                }
            }
        }
    }
    out
}

/// What an export's map gives against the closed form.
#[derive(Debug, Default)]
struct Measured {
    covered: usize,
    /// Largest distance of a covered texel's (r, s) from the closed form, frame fractions.
    max: f64,
    /// Texels the closed form puts 1% inside the frame that the map leaves out.
    missed: usize,
    /// Texels the closed form puts 1% outside the frame that the map covers.
    extra: usize,
    /// Covered texels on the far side of the model (z < -0.5).
    behind: usize,
}

/// Exports `mesh` with a wrapped decal of `size` centred at `center` (viewed along −z) and
/// measures its map against `exact` (tangent-plane coordinates of a surface point, world
/// units, along R_c and U_c).
fn export_and_measure(
    mesh: &MeshData,
    center: [f64; 3],
    size: [f64; 2],
    exact: impl Fn(DVec3) -> DVec2,
) -> Measured {
    let (_dir, out) = export_wrapped(mesh, center, size, ("--decal", decal_grid(512)));
    let report = std::fs::read_to_string(out.join("report.json")).expect("report");
    assert!(report.contains("\"mapping\": \"wrapped\""), "{report}");
    measure(&out.join("surface.map.exr"), mesh, size, exact)
}

/// Exports `mesh` (one material, "surface", textured at [`TEXELS`]²) with a wrapped decal of
/// `size` centred at `center`, viewed along −z, whose one channel is `image` given by `flag`;
/// the folder it lives in and the export's.
fn export_wrapped(
    mesh: &MeshData,
    center: [f64; 3],
    size: [f64; 2],
    (flag, image): (&str, image::RgbaImage),
) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().expect("temp");
    let model = dir.path().join("surface.glb");
    let texture = png_bytes(&image::RgbaImage::from_pixel(
        TEXELS,
        TEXELS,
        image::Rgba([200, 200, 200, 255]),
    ))
    .expect("png");
    let material = MaterialData {
        name: "surface".into(),
        png: texture,
        normal_png: None,
        metallic_roughness_png: None,
    };
    std::fs::write(&model, glb(std::slice::from_ref(mesh), &[material])).expect("model");
    let decal = dir.path().join("decal.png");
    image.save(&decal).expect("decal");
    let out = dir.path().join("out");
    let numbers = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let run = Command::new(env!("CARGO_BIN_EXE_isodecal"))
        .args(["export", "--mapping", "wrapped", "--network", "auto"])
        .arg("--model")
        .arg(&model)
        .arg(flag)
        .arg(&decal)
        .args([
            "--center",
            &numbers(&center),
            "--view",
            "0,0,-1",
            "--up",
            "0,1,0",
        ])
        .args(["--size", &numbers(&size)])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("isodecal runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    (dir, out)
}

fn measure(
    map: &Path,
    mesh: &MeshData,
    size: [f64; 2],
    exact: impl Fn(DVec3) -> DVec2,
) -> Measured {
    let map = image::open(map).expect("map").to_rgba32f();
    let mut m = Measured::default();
    let mut seen = vec![false; (TEXELS * TEXELS) as usize];
    for (k, p) in texel_points(mesh) {
        if std::mem::replace(&mut seen[k], true) {
            continue;
        }
        let q = exact(p);
        let want = DVec2::new(q.x / size[0] + 0.5, 0.5 - q.y / size[1]);
        let px = map.as_raw()[k * 4..k * 4 + 4].to_vec();
        let covered = px[2] == 1.0;
        let inside = |rs: DVec2, e: f64| rs.min_element() >= e && rs.max_element() <= 1.0 - e;
        if covered {
            m.covered += 1;
            let got = DVec2::new(f64::from(px[0]), f64::from(px[1]));
            m.max = m.max.max((got - want).length());
            m.extra += usize::from(!inside(want, -0.01));
            m.behind += usize::from(p.z < -0.5);
        } else {
            m.missed += usize::from(inside(want, 0.01));
        }
    }
    m
}

#[test]
fn cylinder_label_is_the_unrolled_strip_and_goes_round_the_back() {
    let n = 256;
    let mesh = revolved(n, 16, |v| (1.0, 4.0 * v - 2.0));
    // The anchor on the facet the frame's center sees: the polygon's perimeter from there.
    let perimeter = |p: DVec3| {
        let phi = p.x.atan2(p.z).rem_euclid(2.0 * PI);
        let side = 2.0 * (PI / n as f64).sin();
        let i = ((phi / (2.0 * PI) * n as f64).floor() as usize).min(n - 1);
        let a = 2.0 * PI * i as f64 / n as f64;
        i as f64 * side + DVec2::new(p.x - a.sin(), p.z - a.cos()).length()
    };
    let total = 2.0 * n as f64 * (PI / n as f64).sin();
    // Wider than half the circumference: 5.6 of its 6.28.
    let center = [0.13, 0.2, 5.0];
    // Where the line x = 0.13 meets the facet in front.
    let i = (0.13f64.asin() / (2.0 * PI) * n as f64).floor();
    let (a0, a1) = (2.0 * PI * i / n as f64, 2.0 * PI * (i + 1.0) / n as f64);
    let t = (0.13 - a0.sin()) / (a1.sin() - a0.sin());
    let anchor = DVec3::new(0.13, 0.2, a0.cos() + t * (a1.cos() - a0.cos()));
    let m = export_and_measure(&mesh, center, [5.6, 2.0], |p| {
        let mut along = perimeter(p) - perimeter(anchor);
        along -= total * (along / total).round();
        DVec2::new(along, p.y - anchor.y)
    });
    eprintln!("cylinder: {m:?}");
    assert!(m.covered > 100_000, "{m:?}");
    assert!(m.max < 1e-3, "{m:?}");
    assert_eq!((m.missed, m.extra), (0, 0), "{m:?}");
    assert!(m.behind > 20_000, "{m:?}");
}

/// The anchor of a frame centred at (x, y, 5) looking along −z: the nearest hit, its facet's
/// normal toward the viewer, and the decal's axes there R_c, U_c (SPEC "Wrapped decals").
fn anchor(mesh: &MeshData, x: f64, y: f64) -> (DVec3, DVec3, DVec3) {
    let corner = |k: u32| DVec3::from_array(mesh.positions[k as usize].map(f64::from));
    let mut best: Option<(f64, DVec3)> = None;
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [corner(t[0]), corner(t[1]), corner(t[2])];
        let n = (b - a).cross(c - a);
        if n.z.abs() < 1e-12 {
            continue;
        }
        // The point of the triangle's plane at (x, y), and whether it lies inside.
        let z = a.z - (n.x * (x - a.x) + n.y * (y - a.y)) / n.z;
        let p = DVec3::new(x, y, z);
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|(u, v)| (*v - *u).cross(p - *u).dot(n) >= -1e-15);
        if inside && best.is_none_or(|(bz, _)| z > bz) {
            best = Some((z, n.normalize()));
        }
    }
    let (z, mut n) = best.expect("the frame's center sees the surface");
    if n.z < 0.0 {
        n = -n;
    }
    let right = (DVec3::X - n * n.x).normalize();
    (DVec3::new(x, y, z), n, right)
}

#[test]
fn frustum_label_is_its_development() {
    let n = 128;
    // Radius 1.5 at y = −1 to 0.9 at y = 1: the pyramid's apex at y = 4.
    let mesh = revolved(n, 12, |v| (1.5 - 0.6 * v, 2.0 * v - 1.0));
    let apex = DVec3::new(0.0, 4.0, 0.0);
    let base = |i: usize| {
        let a = 2.0 * PI * i as f64 / n as f64;
        DVec3::new(1.5 * a.sin(), -1.0, 1.5 * a.cos())
    };
    let fan = (base(0) - apex).angle_between(base(1) - apex);
    // Polar angle in the development, from the seam (φ = 0) round to n·fan.
    let unrolled = |p: DVec3| {
        let phi = p.x.atan2(p.z).rem_euclid(2.0 * PI);
        let i = ((phi / (2.0 * PI) * n as f64).floor() as usize).min(n - 1);
        i as f64 * fan + (base(i) - apex).angle_between(p - apex)
    };
    let total = n as f64 * fan;
    let (c, normal, right) = anchor(&mesh, 0.05, 0.1);
    // Measured from the anchor's angle, so that the development does not split at the seam.
    let develop = |p: DVec3| {
        let mut psi = unrolled(p) - unrolled(c);
        psi -= total * (psi / total).round();
        DVec2::new(psi.cos(), psi.sin()) * (p - apex).length()
    };
    let up = normal.cross(right);
    let e = 1e-5;
    let dr = ((develop(c + right * e) - develop(c)) / e).normalize();
    let du = ((develop(c + up * e) - develop(c)) / e).normalize();
    let m = export_and_measure(&mesh, [0.05, 0.1, 5.0], [3.0, 1.4], |p| {
        let d = develop(p) - develop(c);
        DVec2::new(d.dot(dr), d.dot(du))
    });
    eprintln!("frustum: {m:?}");
    assert!(m.covered > 100_000, "{m:?}");
    assert!(m.max < 1e-3, "{m:?}");
    assert_eq!((m.missed, m.extra), (0, 0), "{m:?}");
}

#[test]
fn sphere_label_is_the_spheres_log_map_within_its_facets() {
    // Poles of zero-area triangles and a split seam.
    let mesh = revolved(384, 192, |v| ((PI * v).sin(), (PI * v).cos()));
    let (c, _, right_c) = anchor(&mesh, 0.1, 0.15);
    // The sphere's tangent plane at the anchor's direction, the mesh's axes laid on it.
    let n = c.normalize();
    let right = (right_c - n * n.dot(right_c)).normalize();
    let up = n.cross(right);
    let m = export_and_measure(&mesh, [0.1, 0.15, 5.0], [1.2, 1.2], |p| {
        let s = p.normalize();
        let dir = (s - n * n.dot(s)).normalize_or_zero();
        DVec2::new(dir.dot(right), dir.dot(up)) * n.angle_between(s)
    });
    eprintln!("sphere: {m:?}");
    assert!(m.covered > 50_000, "{m:?}");
    assert!(m.max < 1.5e-3, "{m:?}");
    assert_eq!((m.missed, m.extra), (0, 0), "{m:?}");
}

/// A relief wrapped round a cylinder tilts toward the sticker's own right everywhere (R_p the
/// map's direction of growing r, SPEC "Wrapped decals"): the same tilt in tangent space in front
/// and 60° round the side, where the frame's R seen from the front is half as long.
#[test]
fn relief_follows_the_sticker_round_the_cylinder() {
    let mesh = revolved(256, 16, |v| (1.0, 4.0 * v - 2.0));
    // Every decal normal tilted 30° toward the decal's right: (0.5, 0, 0.866).
    let tilt = image::RgbaImage::from_pixel(64, 64, image::Rgba([191, 128, 238, 255]));
    let (_dir, out) = export_wrapped(&mesh, [0.0, 0.2, 5.0], [4.0, 2.0], ("--decal-normal", tilt));
    let normals = image::open(out.join("surface.normal.png"))
        .expect("normal texture")
        .to_rgba8();
    // Texel centres at angle φ round the cylinder, at the anchor's height (v = 0.55).
    let at = |phi: f64| {
        let i = (phi / (2.0 * PI) * f64::from(TEXELS)) as u32;
        normals.get_pixel(i, (0.55 * f64::from(TEXELS)) as u32).0
    };
    let (front, side) = (at(0.02), at(PI / 3.0));
    println!("tangent-space normal in front {front:?}, 60° round {side:?}");
    assert!((i32::from(front[0]) - 191).abs() <= 3, "{front:?}");
    for k in 0..3 {
        assert!(
            (i32::from(front[k]) - i32::from(side[k])).abs() <= 3,
            "{front:?} vs {side:?}"
        );
    }
}
