//! A decal's channels — base colour, relief (normal map), occlusion/roughness/metallic and
//! emission — resampled through one warp map into a material's channel textures, so that every
//! channel lines up exactly. The normal follows the project's convention: the decal's relief is
//! a height field projected along V onto the surface, n = normalize(dz·N + dx·R_p + dy·U_p),
//! encoded in the model's own tangent frame at each texel.

use std::sync::Arc;

use glam::{DVec2, DVec3, DVec4};

use super::decal_image::DecalImage;
use super::resample::{Tap, colour_at, colour_over};
use super::tap_bands::{TapSource, in_bands};
use crate::engine::color::{decode_srgb16, encode_srgb16};
use crate::engine::frame::Frame;
use crate::engine::scene::tangents::{TangentFrame, barycentric};
use crate::engine::scene::{Scene, Texture};

/// The decal's normal map and how to read it.
#[derive(Clone, Debug)]
pub struct NormalLayer {
    /// The map (raw values).
    pub image: Arc<DecalImage>,
    /// Green points down the image (DirectX-style).
    pub green_down: bool,
    /// Scales the normal's x and y before renormalising.
    pub strength: f32,
}

/// Every image of one decal, decoded, and its opacity.
#[derive(Clone, Debug, Default)]
pub struct DecalLayers {
    /// Base colour (linear, premultiplied; alpha the coverage).
    pub colour: Option<Arc<DecalImage>>,
    /// Relief.
    pub normal: Option<NormalLayer>,
    /// Occlusion (R), roughness (G), metallic (B), linear.
    pub orm: Option<Arc<DecalImage>>,
    /// Emissive colour (linear) and strength.
    pub emissive: Option<(Arc<DecalImage>, f32)>,
    /// Grey coverage mask for every channel.
    pub mask: Option<Arc<DecalImage>>,
    /// Opacity in [0, 1].
    pub opacity: f32,
}

/// A material channel a decal can change, by its report name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Channel {
    /// `base_color`.
    BaseColor,
    /// `normal`.
    Normal,
    /// `occlusion`.
    Occlusion,
    /// `roughness`.
    Roughness,
    /// `metallic`.
    Metallic,
    /// `emissive`.
    Emissive,
}

impl Channel {
    /// Every channel, in the order reports list them.
    pub const ALL: [Channel; 6] = [
        Channel::BaseColor,
        Channel::Normal,
        Channel::Occlusion,
        Channel::Roughness,
        Channel::Metallic,
        Channel::Emissive,
    ];

    /// The name in `report.json`.
    pub fn name(self) -> &'static str {
        match self {
            Channel::BaseColor => "base_color",
            Channel::Normal => "normal",
            Channel::Occlusion => "occlusion",
            Channel::Roughness => "roughness",
            Channel::Metallic => "metallic",
            Channel::Emissive => "emissive",
        }
    }
}

impl DecalLayers {
    /// Every layer flipped left–right (a mirrored twin's true mirror image).
    pub fn flipped_left_right(&self) -> Self {
        let flip = |i: &Arc<DecalImage>| Arc::new(i.flipped_left_right());
        Self {
            colour: self.colour.as_ref().map(flip),
            normal: self.normal.as_ref().map(|n| NormalLayer {
                image: flip(&n.image),
                ..n.clone()
            }),
            orm: self.orm.as_ref().map(flip),
            emissive: self.emissive.as_ref().map(|(i, s)| (flip(i), *s)),
            mask: self.mask.as_ref().map(flip),
            opacity: self.opacity,
        }
    }

    /// The first image given (base colour, normal, ORM, emissive): its width scales the error
    /// in decal pixels.
    pub fn main_image(&self) -> Option<&DecalImage> {
        self.colour
            .as_deref()
            .or(self.normal.as_ref().map(|n| &*n.image))
            .or(self.orm.as_deref())
            .or(self.emissive.as_ref().map(|e| &*e.0))
    }

    /// The channels the decal changes.
    pub fn channels(&self) -> Vec<Channel> {
        let mut out = Vec::new();
        if self.colour.is_some() {
            out.push(Channel::BaseColor);
        }
        if self.normal.is_some() {
            out.push(Channel::Normal);
        }
        if self.orm.is_some() {
            out.extend([Channel::Occlusion, Channel::Roughness, Channel::Metallic]);
        }
        if self.emissive.is_some() {
            out.push(Channel::Emissive);
        }
        out
    }

    /// Coverage of the channels besides the colour at a tap: the mask's value `mask`, else
    /// the colour's alpha, else opaque; times opacity and the tap's weight.
    fn coverage(&self, tap: &Tap, mask: Option<f32>, colour: Option<[f32; 4]>) -> f32 {
        let shape = match (mask, colour) {
            (Some(m), _) => m,
            (None, Some(c)) => c[3],
            (None, None) => 1.0,
        };
        shape.clamp(0.0, 1.0) * self.opacity * tap.weight
    }
}

/// A material's textures at one bake size, as the decals composite into them. Normal texels
/// hold glTF's encoding (t + 1)/2 of the tangent-space normal, ORM texels linear values, base
/// colour and emissive texels sRGB; all 16 bits.
#[derive(Clone, Debug, Default)]
pub struct LayerTextures {
    /// Base colour.
    pub colour: Option<Texture>,
    /// Normal.
    pub normal: Option<Texture>,
    /// Occlusion (R), roughness (G), metallic (B).
    pub orm: Option<Texture>,
    /// Emission divided by `emissive_scale`.
    pub emissive: Option<Texture>,
    /// What the emissive texels are multiplied by (above 1 where a decal glows brighter than
    /// a texture holds: `KHR_materials_emissive_strength` in `model.glb`).
    pub emissive_scale: f32,
}

/// Where the decal lands: the scene, its tangents and the decal's frame.
#[derive(Clone, Copy)]
pub struct Surface<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Every vertex's tangent (world).
    pub tangents: &'a [DVec4],
    /// The decal's frame (R and U).
    pub frame: &'a Frame,
    /// A wrapped decal's map: its R_p and U_p follow the surface.
    pub wrapped: Option<&'a crate::engine::geodesic::WrappedMap>,
}

impl Surface<'_> {
    /// The decal's right and up at a point of triangle `tri` (SPEC "Material decals", "Wrapped
    /// decals"), before their components along the normal are removed.
    fn axes(&self, tri: u32) -> (DVec3, DVec3) {
        self.wrapped
            .and_then(|w| w.surface_axes(self.scene, tri))
            .unwrap_or((self.frame.right, self.frame.up))
    }
}

/// Composites every channel of `layers` at the taps of `taps` into
/// `targets` (each channel the decal has must have its texture there; those missing are left
/// out).
pub fn composite_layers(
    taps: &dyn TapSource,
    layers: &DecalLayers,
    surface: Surface<'_>,
    targets: &mut LayerTextures,
) {
    let Some((w, h)) = texture_size(targets) else {
        return;
    };
    let scale = targets.emissive_scale.max(1e-6);
    let texels = [
        &mut targets.colour,
        &mut targets.normal,
        &mut targets.orm,
        &mut targets.emissive,
    ]
    .map(|t| t.as_mut().map(|t| &mut t.texels[..]));
    in_bands(taps, w, h, texels, |band, first, texels| {
        let [colour_tex, normal_tex, orm_tex, emissive_tex] = texels;
        for tap in band {
            let i = (tap.texel - first) as usize;
            let mask = layers
                .mask
                .as_ref()
                .map(|m| colour_at(m, tap)[0].clamp(0.0, 1.0));
            let colour = layers.colour.as_ref().map(|c| colour_at(c, tap));
            let alpha = layers.coverage(tap, mask, colour);
            if let (Some(mut c), Some(tex)) = (colour, colour_tex.as_deref_mut()) {
                if let Some(m) = mask {
                    c = c.map(|v| v * m);
                }
                tex[i] = colour_over(c, layers.opacity * tap.weight, tex[i]);
            }
            if let (Some(layer), Some(tex)) = (&layers.normal, normal_tex.as_deref_mut()) {
                let frame = tap_frame(surface.scene, surface.tangents, tap, w, h);
                let d = decal_normal(layer, tap);
                let current = frame.decode(decode_unit(tex[i]));
                let n = relief_normal(d, current, surface.axes(tap.tri));
                let baked = ((1.0 - f64::from(alpha)) * current + f64::from(alpha) * n)
                    .try_normalize()
                    .unwrap_or(current);
                tex[i] = encode_unit(frame.encode(baked), tex[i][3]);
            }
            if let (Some(image), Some(tex)) = (&layers.orm, orm_tex.as_deref_mut()) {
                let v = colour_at(image, tap);
                let base = tex[i];
                tex[i] = std::array::from_fn(|k| {
                    if k == 3 {
                        return base[3];
                    }
                    let b = f32::from(base[k]) / 65535.0;
                    unit16(b + alpha * (v[k] - b))
                });
            }
            if let (Some((image, strength)), Some(tex)) =
                (&layers.emissive, emissive_tex.as_deref_mut())
            {
                let e = colour_at(image, tap);
                let base = decode_srgb16(tex[i]);
                let mut out = base;
                for k in 0..3 {
                    out[k] = base[k] + alpha * (e[k] * strength / scale - base[k]);
                }
                tex[i] = encode_srgb16(out);
            }
        }
    });
}

fn texture_size(t: &LayerTextures) -> Option<(u32, u32)> {
    [&t.colour, &t.normal, &t.orm, &t.emissive]
        .into_iter()
        .flatten()
        .next()
        .map(|t| (t.width, t.height))
}

/// The tangent frame of the surface a tap's texel shows (its texel centre's UV placed in the
/// tap's triangle).
fn tap_frame(scene: &Scene, tangents: &[DVec4], tap: &Tap, w: u32, h: u32) -> TangentFrame {
    let (i, j) = (tap.texel % w, tap.texel / w);
    let uv = DVec2::new(
        (f64::from(i) + 0.5) / f64::from(w) + f64::from(tap.tile[0]),
        (f64::from(j) + 0.5) / f64::from(h) + f64::from(tap.tile[1]),
    );
    let tri = tap.tri as usize;
    TangentFrame::at(scene, tangents, tri, barycentric(scene.uv_corners(tri), uv))
}

/// The decal normal d at a tap: raw values to [-1, 1], green flipped for DirectX-style maps,
/// x and y scaled by the strength, unit length.
fn decal_normal(layer: &NormalLayer, tap: &Tap) -> DVec3 {
    let v = colour_at(&layer.image, tap);
    let mut d = DVec3::new(
        2.0 * f64::from(v[0]) - 1.0,
        2.0 * f64::from(v[1]) - 1.0,
        2.0 * f64::from(v[2]) - 1.0,
    );
    if layer.green_down {
        d.y = -d.y;
    }
    let s = f64::from(layer.strength);
    DVec3::new(d.x * s, d.y * s, d.z)
        .try_normalize()
        .unwrap_or(DVec3::Z)
}

/// The world normal a decal normal `d` stands for on a surface of shading normal `n`:
/// normalize(dz·N + dx·R_p + dy·U_p), R_p and U_p the decal's right and up there (`axes`: the
/// frame's, or a wrapped decal's on the surface) with their components along N removed.
pub fn relief_normal(d: DVec3, n: DVec3, axes: (DVec3, DVec3)) -> DVec3 {
    let (right, up) = axes;
    let rp = right - right.dot(n) * n;
    let up = up - up.dot(n) * n;
    (d.z * n + d.x * rp + d.y * up).try_normalize().unwrap_or(n)
}

/// A 16-bit texel's RGB as a vector in [-1, 1]³ (glTF: 2·value − 1).
pub fn decode_unit(t: [u16; 4]) -> DVec3 {
    let f = |v: u16| 2.0 * f64::from(v) / 65535.0 - 1.0;
    DVec3::new(f(t[0]), f(t[1]), f(t[2]))
}

/// A unit vector as a 16-bit texel ((v + 1)/2), alpha kept.
pub fn encode_unit(v: DVec3, alpha: u16) -> [u16; 4] {
    let f = |x: f64| unit16(((x + 1.0) * 0.5) as f32);
    [f(v.x), f(v.y), f(v.z), alpha]
}

fn unit16(x: f32) -> u16 {
    (x.clamp(0.0, 1.0) * 65535.0).round() as u16
}
