//! The binary form of serde values that checkpoints are made of: postcard (a compact,
//! maintained serde format; an f64 is its 8 little-endian bytes, so every value comes back with
//! the same bits). A leaf: the solver encodes its state with it, [`crate::checkpoint`] wraps
//! the result in a file with a version and a checksum.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Error, Result};

/// `value` as bytes.
pub fn encode<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>> {
    postcard::to_allocvec(value).map_err(encoding_error)
}

/// [`encode`] appending to `out` (after what it holds).
pub fn encode_into<T: Serialize + ?Sized>(value: &T, out: &mut Vec<u8>) -> Result<()> {
    *out = postcard::to_extend(value, std::mem::take(out)).map_err(encoding_error)?;
    Ok(())
}

fn encoding_error(e: postcard::Error) -> Error {
    Error::Io { context: "encoding the state".into(), source: std::io::Error::other(e) }
}

/// The value encoded in `bytes`, which must hold exactly one (trailing bytes are an error);
/// `what` names it in the error (bad input: exit 2).
pub fn decode<T: DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T> {
    let (value, rest) =
        postcard::take_from_bytes::<T>(bytes).map_err(|e| Error::input(format!("{what} cannot be decoded ({e})")))?;
    if !rest.is_empty() {
        return Err(Error::input(format!("{what} has {} bytes left over after its end", rest.len())));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_come_back_with_their_bits() {
        let v = vec![0.1, -0.0, f64::MIN_POSITIVE / 3.0, f64::NAN, f64::INFINITY, 1e300, std::f64::consts::PI];
        let back: Vec<f64> = decode(&encode(&v).expect("encode"), "test").expect("decode");
        assert_eq!(
            v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            back.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn encode_into_appends_what_encode_makes() {
        let v = (7u32, vec![0.5f64, -3.25], "x".to_owned());
        let mut out = vec![1u8, 2, 3];
        encode_into(&v, &mut out).expect("encode");
        assert_eq!(out[..3], [1, 2, 3]);
        assert_eq!(out[3..], encode(&v).expect("encode")[..]);
    }

    #[test]
    fn short_or_long_input_is_refused() {
        let bytes = encode(&(1u64, 2.5f64)).expect("encode");
        assert!(decode::<(u64, f64)>(&bytes[..bytes.len() - 1], "x").is_err());
        let mut long = bytes.clone();
        long.push(0);
        assert!(matches!(decode::<(u64, f64)>(&long, "x"), Err(Error::Input(m)) if m.contains("left over")));
    }
}
