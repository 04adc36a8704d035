//! The ground floor of writing: files replaced atomically, and folders filled with all of a set
//! of files or none. Project saves, exports and the editor's recent-files list all write
//! through here.

mod atomic_write;
#[cfg(target_os = "linux")]
mod folder_swap;
mod write_control;

pub use atomic_write::{TEMP_MARK, atomic_write, write_all_or_nothing};
#[cfg(target_os = "linux")]
pub use folder_swap::STAGE_MARK;
pub use write_control::{request_stop, stop_requested, writing};
