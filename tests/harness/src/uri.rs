//! `file:` URIs for `fmuResourceLocation` (RFC 3986 / RFC 8089).

use std::path::Path;

use crate::HarnessError;

/// Builds a `file:///…` URI for an absolute path, percent-encoding every
/// byte outside RFC 3986's unreserved set (`A–Z a–z 0–9 - . _ ~`) except the
/// path separator `/`. Non-ASCII characters are encoded as their UTF-8 bytes.
///
/// The path is made absolute (relative to the current directory) but not
/// canonicalised, so it need not exist. On Unix, non-UTF-8 file names are
/// encoded byte by byte.
///
/// ```
/// let uri = fmi_harness::file_uri("/tmp/my fmu/resources".as_ref()).unwrap();
/// // "file:///tmp/my%20fmu/resources"; on Windows the path is on the current drive:
/// // "file:///C:/tmp/my%20fmu/resources".
/// assert!(uri.starts_with("file:///") && uri.ends_with("/tmp/my%20fmu/resources"));
/// ```
pub fn file_uri(path: &Path) -> Result<String, HarnessError> {
    let abs = std::path::absolute(path).map_err(|source| HarnessError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bytes = path_bytes(&abs)?;
    let mut uri = String::with_capacity(bytes.len() + 8);
    uri.push_str("file://");
    if bytes.first() != Some(&b'/') {
        // Windows drive paths ("C:/x") get the leading slash of the
        // authority-less absolute form: file:///C:/x
        uri.push('/');
    }
    for &b in &bytes {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => {
                uri.push(b as char)
            }
            // Keep a drive letter's colon readable ("C:"); elsewhere encode.
            b':' if cfg!(windows) => uri.push(':'),
            _ => uri.push_str(&format!("%{b:02X}")),
        }
    }
    Ok(uri)
}

#[cfg(unix)]
fn path_bytes(p: &Path) -> Result<Vec<u8>, HarnessError> {
    use std::os::unix::ffi::OsStrExt;
    Ok(p.as_os_str().as_bytes().to_vec())
}

#[cfg(not(unix))]
fn path_bytes(p: &Path) -> Result<Vec<u8>, HarnessError> {
    let s = p.to_str().ok_or_else(|| {
        HarnessError::InvalidArgument(format!("path {} is not valid Unicode", p.display()))
    })?;
    // Drop the verbatim prefix, use forward slashes.
    let s = s.strip_prefix(r"\\?\").unwrap_or(s);
    Ok(s.replace('\\', "/").into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The URI of an absolute Unix-style path: `file:///tmp/x` on Unix; on Windows such a
    /// path is on the current drive, `file:///Z:/tmp/x` (Wine maps `/` to `Z:`).
    fn expected(rest: &str) -> String {
        if cfg!(windows) {
            let root = std::path::absolute(Path::new("/")).unwrap();
            let drive = root
                .to_str()
                .unwrap()
                .trim_end_matches(['\\', '/'])
                .to_string();
            assert!(drive.len() == 2 && drive.ends_with(':'), "{drive}");
            format!("file:///{drive}{rest}")
        } else {
            format!("file://{rest}")
        }
    }

    #[test]
    fn plain_path() {
        assert_eq!(
            file_uri(Path::new("/tmp/fmu/resources")).unwrap(),
            expected("/tmp/fmu/resources")
        );
    }

    #[test]
    fn spaces_and_reserved_characters_are_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/tmp/my fmu/a#b?c%d[1]/res")).unwrap(),
            expected("/tmp/my%20fmu/a%23b%3Fc%25d%5B1%5D/res")
        );
    }

    #[test]
    fn non_ascii_is_utf8_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/tmp/Weiche ü")).unwrap(),
            expected("/tmp/Weiche%20%C3%BC")
        );
    }

    #[test]
    fn relative_paths_become_absolute() {
        let uri = file_uri(Path::new("some dir")).unwrap();
        assert!(uri.starts_with("file:///"), "{uri}");
        assert!(uri.ends_with("/some%20dir"), "{uri}");
    }

    #[cfg(windows)]
    #[test]
    fn windows_drive_paths_keep_the_drive_and_use_forward_slashes() {
        assert_eq!(
            file_uri(Path::new(r"C:\Users\rail fan\fmu\resources")).unwrap(),
            "file:///C:/Users/rail%20fan/fmu/resources"
        );
    }
}
