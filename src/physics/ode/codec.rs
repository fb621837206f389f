//! The byte codec of saved states: little-endian fixed-width values, read from the front of a
//! byte slice with a clear error for a truncated state. Every plant's save writes its state
//! through [`put_f64`] and [`put_u64`] (and single bytes), its load reads it back with the
//! `take_*` readers; the FMI layer adds magic, version, GUID and checksum around it.

fn take<'a>(bytes: &mut &'a [u8], n: usize) -> Result<&'a [u8], String> {
    if bytes.len() < n {
        return Err("state is truncated".into());
    }
    let (a, b) = bytes.split_at(n);
    *bytes = b;
    Ok(a)
}

/// Reads a little-endian u32 from the front of `bytes`.
pub fn take_u32(bytes: &mut &[u8]) -> Result<u32, String> {
    Ok(u32::from_le_bytes(take(bytes, 4)?.try_into().unwrap()))
}

/// Reads a little-endian u64 from the front of `bytes`.
pub fn take_u64(bytes: &mut &[u8]) -> Result<u64, String> {
    Ok(u64::from_le_bytes(take(bytes, 8)?.try_into().unwrap()))
}

/// Reads a little-endian f64 from the front of `bytes`.
pub fn take_f64(bytes: &mut &[u8]) -> Result<f64, String> {
    Ok(f64::from_bits(take_u64(bytes)?))
}

/// Reads one byte from the front of `bytes`.
pub fn take_u8(bytes: &mut &[u8]) -> Result<u8, String> {
    Ok(take(bytes, 1)?[0])
}

/// Appends `x` bit for bit (little-endian): a restore gives the same bits.
pub fn put_f64(out: &mut Vec<u8>, x: f64) {
    out.extend_from_slice(&x.to_bits().to_le_bytes());
}

/// Appends `n` (little-endian).
pub fn put_u64(out: &mut Vec<u8>, n: u64) {
    out.extend_from_slice(&n.to_le_bytes());
}
