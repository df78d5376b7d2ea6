use super::*;

#[test]
fn fields_are_length_prefixed() {
    let mut f = Fingerprint::new();
    f.bytes("ab", b"c");
    let mut g = Fingerprint::new();
    g.bytes("a", b"bc");
    assert_ne!(f, g);
    assert_eq!(f.as_bytes(), b"ab\x01\0\0\0\0\0\0\0c");
}
