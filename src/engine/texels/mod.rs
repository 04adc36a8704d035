//! The texel grid of a material's texture: triangles rasterised into it ([`uv_raster`]), texel →
//! sample lookups kept in tiles ([`texel_lookup`], with exact division by the width:
//! [`divisor`]), the gutters padded across UV seams ([`seam_padding`]), and a unique layout made
//! where the model reuses texture space ([`unique_layout`]).

pub mod divisor;
pub mod seam_padding;
pub mod texel_lookup;
pub mod unique_layout;
pub mod uv_raster;
