//! The words an export shares between its files and its report: names made safe for a file
//! system, and the remedy the report and the command line give for shared texture space.

/// How the export's report asks for a unique layout: by the command line's flag.
pub const UNIQUE_LAYOUT_REMEDY: &str = " (--unique-layout)";

/// A material or decal name made safe for a file name: ASCII letters, digits, `-`, `_` and `.`
/// kept, everything else `_`, at most [`FILE_SAFE_MAX`] characters.
pub fn file_safe(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    // File systems take 255 bytes a name; a texture's name adds a decal's and a suffix.
    let s: String = s.trim_matches('.').chars().take(FILE_SAFE_MAX).collect();
    if s.is_empty() { "unnamed".into() } else { s }
}

/// The longest a material's or decal's name is kept in a file name (its characters are ASCII).
const FILE_SAFE_MAX: usize = 96;
