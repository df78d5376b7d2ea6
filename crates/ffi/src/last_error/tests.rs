use super::*;

fn message() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: `buf` holds 256 writable bytes.
    let n = unsafe { rmpc_last_error(buf.as_mut_ptr().cast(), buf.len()) };
    String::from_utf8(buf[..n.min(255)].to_vec()).unwrap()
}

#[test]
fn a_panic_is_caught_and_becomes_a_status() {
    let s = guard(|| panic!("boom {}", 42));
    assert_eq!(s, RmpcStatus::Panic);
    assert_eq!(message(), "internal error (a panic was caught): boom 42");
    let s = guard(|| std::panic::panic_any(7_u8));
    assert_eq!((s, message().ends_with("(no message)")), (RmpcStatus::Panic, true));
    assert_eq!(guard(|| Ok(())), RmpcStatus::Ok);
    assert_eq!(message(), "");
    let s = guard(|| Err(Fail::new(RmpcStatus::Io, "disk")));
    assert_eq!((s, message()), (RmpcStatus::Io, "disk".to_string()));
}

#[test]
fn truncation_keeps_whole_characters() {
    let _ = guard(|| Err(Fail::new(RmpcStatus::BadArgument, "ε = ∞")));
    let mut buf = [0xffu8; 4];
    // SAFETY: `buf` holds 4 writable bytes.
    let n = unsafe { rmpc_last_error(buf.as_mut_ptr().cast(), buf.len()) };
    // "ε" is 2 bytes, " " 1, "=" 1: 3 bytes fit, "=" stays out of a 4-byte buffer.
    assert_eq!(n, "ε = ∞".len());
    assert_eq!(&buf, b"\xce\xb5 \0");
}

#[test]
fn long_messages_are_cut_at_a_character_boundary() {
    let long = "é".repeat(MESSAGE_CAPACITY); // 2 bytes each
    let _ = guard(|| Err(Fail::new(RmpcStatus::BadArgument, long.clone())));
    // SAFETY: null with length 0 writes nothing.
    assert_eq!(unsafe { rmpc_last_error(std::ptr::null_mut(), 0) }, MESSAGE_CAPACITY);
    let odd = format!("x{long}");
    let _ = guard(|| Err(Fail::new(RmpcStatus::BadArgument, odd)));
    // SAFETY: as above.
    assert_eq!(unsafe { rmpc_last_error(std::ptr::null_mut(), 0) }, MESSAGE_CAPACITY - 1);
}
