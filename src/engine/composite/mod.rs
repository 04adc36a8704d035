//! Compositing (the paper's last step and what carries it to every material channel): the decal
//! image read ([`decal_image`]), resampled through a warp map into a texture ([`resample`], written
//! band by band of rows: [`tap_bands`]), its relief, ORM and emission layers ([`decal_layers`]) into
//! the material's channel textures ([`material_channels`]), and the isometry error as a picture
//! ([`error_heat`]).

pub mod decal_image;
pub mod decal_layers;
pub mod error_heat;
pub mod material_channels;
pub mod resample;
pub mod tap_bands;
pub mod text_layout;
pub mod vector_image;
