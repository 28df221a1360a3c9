//! FNV-1a hashes: the GUID (128 bit, of the modelDescription), the instance tag and the
//! checksum of serialized FMU states (64 bit). Not cryptographic: they detect mix-ups and
//! corruption, not tampering.

/// FNV-1a, 128 bit.
pub fn fnv1a_128(data: &[u8]) -> u128 {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for &b in data {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    h
}

/// FNV-1a, 64 bit.
pub fn fnv1a_64(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}
