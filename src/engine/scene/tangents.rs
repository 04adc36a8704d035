//! Vertex tangents for normal mapping: MikkTSpace (the `bevy_mikktspace` crate, the algorithm
//! Blender, Substance and the glTF sample renderers share) where a mesh has no TANGENT, and the
//! tangent frame of a surface point as glTF 2.0 reads a normal texture there.

use glam::{DMat3, DVec2, DVec3, DVec4};

use super::Scene;

/// A triangle list with its vertex attributes, as MikkTSpace reads it.
struct Mesh<'a> {
    positions: &'a [DVec3],
    normals: &'a [DVec3],
    uvs: &'a [DVec2],
    triangles: &'a [[u32; 3]],
    out: Vec<Option<[f32; 4]>>,
}

impl Mesh<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.triangles[face][vert] as usize
    }
}

impl bevy_mikktspace::Geometry for Mesh<'_> {
    fn num_faces(&self) -> usize {
        self.triangles.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.vertex(face, vert)].as_vec3().to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.normals[self.vertex(face, vert)].as_vec3().to_array()
    }

    /// glTF's v runs downward: MikkTSpace sees (u, 1 − v), so its bitangent points toward
    /// image-up (−∂P/∂v), the convention of glTF normal textures.
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.uvs[self.vertex(face, vert)];
        [uv.x as f32, (1.0 - uv.y) as f32]
    }

    fn set_tangent(
        &mut self,
        tangent_space: Option<bevy_mikktspace::TangentSpace>,
        face: usize,
        vert: usize,
    ) {
        let v = self.vertex(face, vert);
        if let Some(t) = tangent_space {
            self.out[v] = Some(t.tangent_encoded());
        }
    }
}

/// MikkTSpace tangents (xyz unit, w the bitangent's sign) of a triangle list. Vertices it
/// leaves without one (unreferenced), or with one of no length (where the UVs of every triangle
/// around it are degenerate, as at a pole where a UV row meets in one point), get a unit vector
/// across their normal: glTF requires every TANGENT to be unit, and a viewer shades a zero one
/// black or NaN.
pub fn mikktspace_tangents(
    positions: &[DVec3],
    normals: &[DVec3],
    uvs: &[DVec2],
    triangles: &[[u32; 3]],
) -> Vec<[f32; 4]> {
    let n = positions.len();
    let valid = normals.len() == n
        && uvs.len() == n
        && triangles.iter().flatten().all(|&i| (i as usize) < n);
    let mut mesh = Mesh {
        positions,
        normals,
        uvs,
        triangles: if valid { triangles } else { &[] },
        out: vec![None; n],
    };
    if !triangles.is_empty() && valid {
        // The crate's error type has no variants: generation cannot fail.
        let _ = bevy_mikktspace::generate_tangents(&mut mesh);
    }
    mesh.out
        .iter()
        .enumerate()
        .map(|(v, t)| {
            t.and_then(unit_tangent).unwrap_or_else(|| {
                let normal = normals.get(v).copied().unwrap_or(DVec3::Z);
                across(normal).extend(1.0).as_vec4().to_array()
            })
        })
        .collect()
}

/// `t` with its xyz made unit and w its sign, or `None` where xyz has no direction.
fn unit_tangent(t: [f32; 4]) -> Option<[f32; 4]> {
    let xyz = glam::Vec3::new(t[0], t[1], t[2]);
    let len = xyz.length();
    if !len.is_finite() || len < 1e-6 {
        return None;
    }
    let unit = (xyz.as_dvec3() / f64::from(len)).as_vec3();
    Some([unit.x, unit.y, unit.z, if t[3] < 0.0 { -1.0 } else { 1.0 }])
}

/// A unit vector perpendicular to `n` (any, for a zero `n`: x).
pub fn across(n: DVec3) -> DVec3 {
    match n.try_normalize() {
        Some(unit) => unit.any_orthonormal_vector(),
        None => DVec3::X,
    }
}

/// The frame glTF decodes a normal texture in at one surface point: the interpolated vertex
/// normal N_g and tangent T (normalised) and B = (N_g × T)·w, world space.
#[derive(Clone, Copy, Debug)]
pub struct TangentFrame {
    /// Tangent.
    pub t: DVec3,
    /// Bitangent.
    pub b: DVec3,
    /// Interpolated vertex normal.
    pub n: DVec3,
}

impl TangentFrame {
    /// The frame of triangle `tri` at barycentric weights `w` (clamped into the triangle), the
    /// vertices' tangents from `tangents` ([`Scene::complete_tangents`]).
    pub fn at(scene: &Scene, tangents: &[DVec4], tri: usize, w: [f64; 3]) -> Self {
        let w = clamp_weights(w);
        let ids = scene.triangles[tri].map(|v| v as usize);
        let n: DVec3 = (0..3).map(|k| scene.normals[ids[k]] * w[k]).sum();
        let t4: DVec4 = (0..3).map(|k| tangents[ids[k]] * w[k]).sum();
        let n = n.try_normalize().unwrap_or_else(|| face_normal(scene, tri));
        let sign = if t4.w < 0.0 { -1.0 } else { 1.0 };
        let t = t4.truncate().try_normalize().unwrap_or_else(|| across(n));
        Self {
            t,
            b: n.cross(t) * sign,
            n,
        }
    }

    /// The world direction a decoded texel `t` (in [-1, 1]³) stands for:
    /// normalize(t.x·T + t.y·B + t.z·N_g).
    pub fn decode(&self, t: DVec3) -> DVec3 {
        (self.t * t.x + self.b * t.y + self.n * t.z)
            .try_normalize()
            .unwrap_or(self.n)
    }

    /// The unit tangent-space vector that [`TangentFrame::decode`]s to `world` (the frame need
    /// not be orthogonal: the 3×3 system is solved; a degenerate frame is made orthonormal).
    pub fn encode(&self, world: DVec3) -> DVec3 {
        let m = DMat3::from_cols(self.t, self.b, self.n);
        let solved = if m.determinant().abs() > 1e-9 {
            m.inverse() * world
        } else {
            let t = across(self.n);
            DVec3::new(world.dot(t), world.dot(self.n.cross(t)), world.dot(self.n))
        };
        solved.try_normalize().unwrap_or(DVec3::Z)
    }
}

fn clamp_weights(w: [f64; 3]) -> [f64; 3] {
    let c = w.map(|x| if x.is_finite() { x.max(0.0) } else { 0.0 });
    let sum: f64 = c.iter().sum();
    if sum > 1e-12 {
        c.map(|x| x / sum)
    } else {
        [1.0 / 3.0; 3]
    }
}

fn face_normal(scene: &Scene, tri: usize) -> DVec3 {
    let [a, b, c] = scene.corners(tri);
    (b - a).cross(c - a).try_normalize().unwrap_or(DVec3::Z)
}

/// Barycentric weights of `p` in the triangle `uv` (extrapolated outside it; equal thirds for
/// a degenerate triangle).
pub fn barycentric(uv: [DVec2; 3], p: DVec2) -> [f64; 3] {
    let (e1, e2, d) = (uv[1] - uv[0], uv[2] - uv[0], p - uv[0]);
    let det = e1.perp_dot(e2);
    if det.abs() < 1e-300 {
        return [1.0 / 3.0; 3];
    }
    let b = d.perp_dot(e2) / det;
    let c = e1.perp_dot(d) / det;
    [1.0 - b - c, b, c]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// MikkTSpace's tangents of a quad in the xy plane, u along +x and v downward along −y (an
    /// image laid on it upright), every vertex normal `normal`.
    fn quad_tangents(normal: DVec3) -> Vec<[f32; 4]> {
        let positions = [
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 0.0),
        ];
        let uvs = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        let tris = [[0, 3, 2], [0, 2, 1]];
        mikktspace_tangents(&positions, &[normal; 4], &uvs, &tris)
    }

    /// The quad facing +z: MikkTSpace's tangent is +x, its bitangent image-up +y.
    #[test]
    fn tangents_follow_u_and_image_up() {
        for v in &quad_tangents(DVec3::Z) {
            assert!((v[0] - 1.0).abs() < 1e-5 && v[1].abs() < 1e-5, "{v:?}");
            // B = (N × T)·w = (z × x)·w = y·w: image-up is +y.
            assert_eq!(v[3], 1.0);
        }
    }

    #[test]
    fn encode_inverts_decode_on_a_skewed_frame() {
        let f = TangentFrame {
            t: DVec3::new(1.0, 0.2, 0.1).normalize(),
            b: DVec3::new(0.1, 1.0, -0.3).normalize(),
            n: DVec3::new(0.0, 0.1, 1.0).normalize(),
        };
        let world = DVec3::new(0.3, -0.4, 0.8).normalize();
        let t = f.encode(world);
        assert!((t.length() - 1.0).abs() < 1e-12);
        assert!(f.decode(t).angle_between(world) < 1e-9);
    }

    /// A vertex whose normal lies along its surface's ∂P/∂u (the teapot lid's pole, where the
    /// patch's normal is made from degenerate derivatives): MikkTSpace projects the tangent
    /// onto the plane across the normal and gets nothing; the vertex still gets a unit tangent
    /// across its normal (glTF requires it).
    #[test]
    fn a_normal_along_the_tangent_still_gets_a_unit_tangent() {
        for t in quad_tangents(DVec3::X) {
            let xyz = glam::Vec3::new(t[0], t[1], t[2]);
            assert!((xyz.length() - 1.0).abs() < 1e-5, "{t:?}");
            assert!(xyz.dot(glam::Vec3::X).abs() < 1e-5, "{t:?}");
            assert!(t[3] == 1.0 || t[3] == -1.0);
        }
    }
}
