//! The one content digest of the project: 64-bit FNV-1a over length-prefixed parts, written
//! `fnv1a64:<16 hex digits>`. It tells apart inputs that must match — the shards of one batch
//! (`qcar merge`), a study and its checkpoint (`qcar tune --resume`), the candidates a
//! generation asked for and the results told (`--tell`) — not adversaries: it is no
//! cryptographic hash.

/// The digest of `parts`, each prefixed by its length (so no two different lists of parts
/// hash the same text).
pub fn fnv1a64(parts: &[&[u8]]) -> String {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h = OFFSET;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(PRIME);
        }
    };
    for p in parts {
        eat(&(p.len() as u64).to_le_bytes());
        eat(p);
    }
    format!("fnv1a64:{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_are_length_prefixed() {
        assert_ne!(fnv1a64(&[b"ab", b"c"]), fnv1a64(&[b"a", b"bc"]));
        assert_eq!(fnv1a64(&[b"ab", b"c"]), fnv1a64(&[b"ab", b"c"]));
        // no parts: the FNV-1a offset basis itself
        assert_eq!(fnv1a64(&[]), "fnv1a64:cbf29ce484222325");
    }
}
