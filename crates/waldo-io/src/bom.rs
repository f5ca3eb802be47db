//! A leading UTF-8 byte-order mark, which editors on some systems write before JSON and
//! CSV text: every reader drops it before parsing.

/// The UTF-8 byte-order mark, as a `char`.
pub const BOM: char = '\u{feff}';

/// `text` without a leading byte-order mark (editors on some systems write one).
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// `bytes` without a leading UTF-8 byte-order mark.
pub fn strip_bom_bytes(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xef\xbb\xbf".as_slice()).unwrap_or(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_leading_mark_is_dropped() {
        assert_eq!(strip_bom("\u{feff}{}"), "{}");
        assert_eq!(strip_bom("{}"), "{}");
        assert_eq!(strip_bom_bytes(b"\xef\xbb\xbfa,b"), b"a,b");
    }
}
