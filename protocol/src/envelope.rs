//! The versioned envelope every payload travels in: `postcard(version: u16) ++ postcard(body)`.
//!
//! Decoding is total: garbage, truncation, trailing bytes, oversized payloads and unknown versions
//! all come back as a [`DecodeError`], never a panic.

use serde::{de::DeserializeOwned, Serialize};
use thiserror::Error;

/// Bumped on any incompatible change of a message type.
/// 2: records carry an optional signature of their observer.
pub const PROTOCOL_VERSION: u16 = 2;

/// Largest payload accepted (a camera JPEG is the biggest legitimate message, well under this).
pub const MAX_PAYLOAD_BYTES: usize = 4 * 1024 * 1024;

#[derive(Debug, Error, PartialEq, Eq)]
pub enum DecodeError {
    #[error("payload of {0} bytes exceeds the {MAX_PAYLOAD_BYTES}-byte limit")]
    TooLarge(usize),
    #[error("protocol version {found} is not the supported version {PROTOCOL_VERSION}")]
    Version { found: u16 },
    #[error("malformed payload: {0}")]
    Malformed(String),
    #[error("{0} trailing bytes after the message")]
    TrailingBytes(usize),
}

/// Encode `msg` in the current protocol version.
pub fn encode<T: Serialize>(msg: &T) -> Vec<u8> {
    let mut out = postcard::to_allocvec(&PROTOCOL_VERSION).expect("u16 always encodes");
    // postcard only fails on types serde cannot express (maps with non-string keys are fine);
    // our message types are all plain data.
    let body = postcard::to_allocvec(msg).expect("protocol messages always encode");
    out.extend_from_slice(&body);
    out
}

/// Decode a payload of type `T`, checking size, version and that nothing trails the message.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, DecodeError> {
    if bytes.len() > MAX_PAYLOAD_BYTES {
        return Err(DecodeError::TooLarge(bytes.len()));
    }
    let (version, rest): (u16, &[u8]) =
        postcard::take_from_bytes(bytes).map_err(|e| DecodeError::Malformed(e.to_string()))?;
    if version != PROTOCOL_VERSION {
        return Err(DecodeError::Version { found: version });
    }
    let (msg, rest): (T, &[u8]) =
        postcard::take_from_bytes(rest).map_err(|e| DecodeError::Malformed(e.to_string()))?;
    if !rest.is_empty() {
        return Err(DecodeError::TrailingBytes(rest.len()));
    }
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::{Gossip, Pose};
    use crate::{LocationId, Record, RobotId, SimTime};

    fn gossip() -> Gossip {
        Gossip {
            sender: RobotId(3),
            sender_pose: Pose::new(1.0, 2.0, 0.5),
            sent_at: SimTime(1234),
            records: vec![Record {
                person: "ann".into(),
                location: LocationId(2),
                seen_at: SimTime(1000),
                seen_by: RobotId(3),
                signature: None,
            }],
        }
    }

    #[test]
    fn round_trip() {
        let g = gossip();
        assert_eq!(decode::<Gossip>(&encode(&g)).unwrap(), g);
    }

    #[test]
    fn wrong_version_truncation_and_trailing_bytes_are_errors() {
        let mut bytes = encode(&gossip());
        bytes[0] = 9;
        assert_eq!(
            decode::<Gossip>(&bytes),
            Err(DecodeError::Version { found: 9 })
        );
        let bytes = encode(&gossip());
        for cut in 0..bytes.len() {
            assert!(decode::<Gossip>(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(
            decode::<Gossip>(&longer),
            Err(DecodeError::TrailingBytes(1))
        );
    }

    #[test]
    fn oversized_payload_is_refused_before_parsing() {
        let big = vec![0u8; MAX_PAYLOAD_BYTES + 1];
        assert_eq!(
            decode::<Gossip>(&big),
            Err(DecodeError::TooLarge(MAX_PAYLOAD_BYTES + 1))
        );
    }
}
