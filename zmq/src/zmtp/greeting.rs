//! The 64-byte ZMTP 3.x greeting (rfc.zeromq.org 23/ZMTP, 37/ZMTP,
//! "The Greeting"): a 10-byte signature, the version, the security
//! mechanism's name, the as-server flag and filler.

use crate::error::{Error, Result};

/// Length of a ZMTP 3.x greeting, bytes.
pub const GREETING_LEN: usize = 64;

/// The only security mechanism simx speaks.
pub const NULL_MECHANISM: &str = "NULL";

/// Offset of the mechanism name within the greeting.
const MECHANISM_AT: usize = 12;
/// Length of the NUL-padded mechanism field.
const MECHANISM_LEN: usize = 20;

/// What a peer's greeting says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Greeting {
    /// Major version (3 for ZMTP 3.x; a newer peer downgrades to ours).
    pub major: u8,
    /// Minor version (0 for ZMTP 3.0, 1 for 3.1).
    pub minor: u8,
    /// The security mechanism's name, e.g. `NULL`.
    pub mechanism: String,
    /// The as-server flag (meaningless for NULL).
    pub as_server: bool,
}

/// Our greeting: ZMTP 3.1, NULL mechanism.
///
/// The signature's padding ends in 0x01 as libzmq's does (a ZMTP 1.0 peer
/// would read it as a one-byte identity length and see a version it does not
/// know, rather than hang).
pub fn encode_greeting(as_server: bool) -> [u8; GREETING_LEN] {
    let mut g = [0u8; GREETING_LEN];
    g[0] = 0xFF;
    g[8] = 0x01;
    g[9] = 0x7F;
    g[10] = 3;
    g[11] = 1;
    g[MECHANISM_AT..MECHANISM_AT + NULL_MECHANISM.len()].copy_from_slice(NULL_MECHANISM.as_bytes());
    g[32] = u8::from(as_server);
    g
}

/// Check the first bytes of a greeting as they arrive, so that a peer that
/// is not ZMTP 3 is refused after its first wrong byte rather than after 64.
pub fn check_prefix(bytes: &[u8]) -> Result<()> {
    if let Some(&b) = bytes.first() {
        if b != 0xFF {
            return Err(Error::Greeting(
                "no 0xFF signature start: a ZMTP 1.0 peer, or not ZeroMQ at all",
            ));
        }
    }
    if let Some(&b) = bytes.get(9) {
        if b & 1 == 0 {
            return Err(Error::Greeting(
                "signature end without its low bit: a ZMTP 1.0 peer",
            ));
        }
    }
    if let Some(&major) = bytes.get(10) {
        if major < 3 {
            return Err(Error::Greeting(
                "version older than ZMTP 3.0 (a ZeroMQ 3.x or older peer)",
            ));
        }
    }
    Ok(())
}

/// Parse a complete greeting.
pub fn parse_greeting(bytes: &[u8; GREETING_LEN]) -> Result<Greeting> {
    check_prefix(bytes)?;
    let field = &bytes[MECHANISM_AT..MECHANISM_AT + MECHANISM_LEN];
    let name_len = field.iter().position(|&b| b == 0).unwrap_or(MECHANISM_LEN);
    let (name, padding) = field.split_at(name_len);
    if padding.iter().any(|&b| b != 0) || !name.iter().all(|b| b.is_ascii_graphic()) {
        return Err(Error::Greeting(
            "the mechanism field is not an ASCII name padded with NULs",
        ));
    }
    Ok(Greeting {
        major: bytes[10],
        minor: bytes[11],
        mechanism: String::from_utf8_lossy(name).into_owned(),
        as_server: bytes[32] == 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The greeting libzmq 4.3.5 (pyzmq 27.3.0) sent as a REP server, as
    /// captured on loopback (`fixtures/README.md`).
    const LIBZMQ_REP_GREETING: &str =
        "ff00000000000000017f03014e554c4c00000000000000000000000000000000\
         0000000000000000000000000000000000000000000000000000000000000000";

    fn hex(s: &str) -> Vec<u8> {
        (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
            .collect()
    }

    #[test]
    fn our_greeting_is_byte_for_byte_libzmqs() {
        assert_eq!(encode_greeting(false).to_vec(), hex(LIBZMQ_REP_GREETING));
    }

    #[test]
    fn a_libzmq_greeting_parses_as_zmtp_3_1_null() {
        let bytes: [u8; GREETING_LEN] = hex(LIBZMQ_REP_GREETING).try_into().unwrap();
        let g = parse_greeting(&bytes).unwrap();
        assert_eq!((g.major, g.minor), (3, 1));
        assert_eq!(g.mechanism, "NULL");
        assert!(!g.as_server);
    }

    #[test]
    fn a_zmtp_1_0_peer_is_refused_at_its_first_byte() {
        // ZMTP 1.0 starts with a length byte (rfc.zeromq.org 13/ZMTP).
        assert!(check_prefix(&[0x01]).is_err());
    }

    #[test]
    fn a_zmtp_1_0_long_identity_is_refused_at_byte_ten() {
        // 0xFF then an 8-byte length whose last byte makes the tenth byte even.
        let bytes = [0xFF, 0, 0, 0, 0, 0, 0, 0, 0, 0x7E];
        assert!(check_prefix(&bytes[..9]).is_ok());
        assert!(check_prefix(&bytes).is_err());
    }

    #[test]
    fn a_zmtp_2_peer_is_refused_at_its_version_byte() {
        let mut g = encode_greeting(false);
        g[10] = 1; // ZMTP 2.0 sends revision 0x01 here (rfc.zeromq.org 15/ZMTP)
        assert!(check_prefix(&g[..10]).is_ok());
        assert!(check_prefix(&g[..11]).is_err());
    }

    #[test]
    fn a_newer_major_version_is_accepted() {
        let mut g = encode_greeting(true);
        g[10] = 4;
        let parsed = parse_greeting(&g).unwrap();
        assert_eq!(parsed.major, 4);
        assert!(parsed.as_server);
    }

    #[test]
    fn curve_is_reported_by_name() {
        let mut g = encode_greeting(false);
        g[12..17].copy_from_slice(b"CURVE");
        assert_eq!(parse_greeting(&g).unwrap().mechanism, "CURVE");
    }

    #[test]
    fn garbage_after_the_mechanism_name_is_refused() {
        let mut g = encode_greeting(false);
        g[20] = b'X';
        assert!(parse_greeting(&g).is_err());
    }
}
