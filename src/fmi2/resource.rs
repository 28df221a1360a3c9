//! `fmuResourceLocation` of `fmi2Instantiate` as a local folder.
//!
//! FMI 2.0 §2.1.5 passes the FMU's `resources` folder as a URI (RFC 3986). Importers write it
//! in several legal forms: `file:///C:/Temp/My%20FMU/resources/`, `file:/tmp/fmu/resources`,
//! `file://localhost/tmp/...`, with or without a trailing slash, with percent-encoded spaces
//! and non-ASCII bytes. Tools that get this wrong are a common source of "resource not found"
//! errors (fmi-lessons item 7).

use std::path::PathBuf;

/// The folder named by a `file:` URI, or an error saying why the URI names none.
///
/// Accepts `file:/p`, `file:///p`, `file://localhost/p` (the empty and the `localhost`
/// authority are the local machine); percent-decodes the path (UTF-8, `%2F` included); on a
/// Windows-style `file:///C:/x` gives `C:/x`. Other schemes, other hosts and malformed escapes
/// are errors.
pub fn directory_from_uri(uri: &str) -> Result<PathBuf, String> {
    let rest = uri
        .get(..5)
        .filter(|s| s.eq_ignore_ascii_case("file:"))
        .map(|_| &uri[5..])
        .ok_or_else(|| format!("'{uri}' is not a file: URI"))?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        let (host, path) = after.split_at(after.find('/').unwrap_or(after.len()));
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!("'{uri}' names the remote host '{host}'"));
        }
        path
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!("'{uri}' has no absolute path"));
    }
    let decoded = percent_decode(path).ok_or_else(|| format!("'{uri}' has a bad %-escape"))?;
    // `/C:/x` is the drive-letter form (RFC 8089 appendix E.2).
    let b = decoded.as_bytes();
    let local = if b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        decoded[1..].to_owned()
    } else {
        decoded
    };
    Ok(PathBuf::from(local))
}

/// `%XX` escapes decoded to bytes, the result as UTF-8; `None` on a malformed escape or bytes
/// that are not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(uri: &str) -> String {
        directory_from_uri(uri)
            .unwrap()
            .to_string_lossy()
            .into_owned()
    }

    #[test]
    fn decodes_the_forms_importers_write() {
        assert_eq!(dir("file:///tmp/fmu/resources"), "/tmp/fmu/resources");
        assert_eq!(dir("file:/tmp/fmu/resources/"), "/tmp/fmu/resources/");
        assert_eq!(dir("file://localhost/tmp/x"), "/tmp/x");
        assert_eq!(dir("FILE:///tmp/x"), "/tmp/x");
        assert_eq!(dir("file:///tmp/My%20FMU/r%C3%A9s"), "/tmp/My FMU/rés");
        assert_eq!(
            dir("file:///C:/Temp/My%20FMU/resources/"),
            "C:/Temp/My FMU/resources/"
        );
        assert_eq!(dir("file:/Z:/tmp/x"), "Z:/tmp/x");
    }

    #[test]
    fn refuses_what_names_no_local_folder() {
        for bad in [
            "http://example.org/resources",
            "file://server/share/resources",
            "file:relative/path",
            "file:///tmp/bad%2",
            "file:///tmp/bad%zz",
            "file:///tmp/%ff%fe",
            "",
        ] {
            assert!(directory_from_uri(bad).is_err(), "{bad}");
        }
    }
}
