//! Files a scene names: where they are, and their text read with a limit.

/// The file `name` names when the file `naming` names it: beside `naming`.
#[must_use]
pub fn beside(naming: &std::path::Path, name: &str) -> std::path::PathBuf {
    naming.parent().unwrap_or(std::path::Path::new("")).join(name)
}

/// The text of the regular file `path`, at most `limit` bytes; Err(why) otherwise.
pub fn read_text(path: &std::path::Path, limit: u64) -> Result<String, String> {
    use std::io::Read as _;
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return Err("not a file".into());
    }
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(format!("larger than {} MiB", limit >> 20));
    }
    String::from_utf8(bytes)
        .map_err(|e| format!("not text (invalid UTF-8 at byte {})", e.utf8_error().valid_up_to()))
}
