//! Model import, the first stage: a glTF or GLB file checked before any reader trusts it
//! ([`checks`], [`glb_container`]), `EXT_meshopt_compression` decoded ([`meshopt_streams`]), attributes of
//! every component type read ([`accessors`]), the images decoded within the memory budget
//! ([`model_images`]), and the default scene flattened into a
//! [`super::scene::Scene`] ([`gltf_scene`]), with a third-party reader's panic turned into an
//! error ([`panic_guard`]).

pub mod accessors;
pub mod checks;
pub mod files;
pub mod glb_container;
pub mod gltf_scene;
pub mod image_decode;
pub mod meshopt_streams;
mod model_images;
pub mod panic_guard;
mod slot_transforms;
