//! The codec of saved states: every plant's saved state derives serde and goes through
//! [`put`] and [`take`], one compact binary format (postcard: f64 as its 8 little-endian
//! bytes, a restore gives the same bits; integers as varints; enum variants and bools
//! checked), read from the front of a byte slice with an error, not a panic, for a
//! truncated or corrupt state. The loaders validate the values after reading them; the FMI
//! layer adds magic, version, GUID and checksum around it all.

use serde::{de::DeserializeOwned, Serialize};

/// Appends `value` in the codec's format.
pub fn put<T: Serialize + ?Sized>(out: &mut Vec<u8>, value: &T) {
    let buf = std::mem::take(out);
    // Writing into a Vec cannot run out of room, and the saved types hold only fixed-size
    // values and sequences of known length: postcard has no error to give here.
    *out = postcard::to_extend(value, buf).expect("a saved state always encodes");
}

/// Reads a `T` from the front of `bytes` and moves past it; Err for a truncated or corrupt
/// state (too few bytes, a bool not 0 or 1, an unknown enum variant, an oversized varint).
pub fn take<T: DeserializeOwned>(bytes: &mut &[u8]) -> Result<T, String> {
    let (value, rest) = postcard::take_from_bytes(bytes)
        .map_err(|e| format!("state is truncated or corrupt ({e})"))?;
    *bytes = rest;
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every f64 bit pattern that matters (signed zeros, subnormals, infinities, NaN payloads)
    /// comes back with the same bits, and every cut of the bytes is refused.
    #[test]
    fn f64_round_trips_bit_for_bit_and_cuts_are_refused() {
        let xs = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE / 2.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::from_bits(0x7ff8_0000_dead_beef),
            std::f64::consts::PI,
        ];
        let mut out = Vec::new();
        put(&mut out, &(xs, 7u64, true));
        let mut b = &out[..];
        let (back, n, flag): ([f64; 7], u64, bool) = take(&mut b).unwrap();
        assert!(b.is_empty());
        assert_eq!(xs.map(f64::to_bits), back.map(f64::to_bits));
        assert_eq!((n, flag), (7, true));
        for cut in 0..out.len() {
            assert!(
                take::<([f64; 7], u64, bool)>(&mut &out[..cut]).is_err(),
                "{cut}"
            );
        }
        // A bool byte other than 0 or 1 is refused, not read as true.
        let mut bad = out.clone();
        *bad.last_mut().unwrap() = 2;
        assert!(take::<([f64; 7], u64, bool)>(&mut &bad[..]).is_err());
    }
}
