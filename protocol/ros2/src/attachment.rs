//! The attachment rmw_zenoh puts on every sample, and without which its subscribers drop the
//! sample: sequence number (i64 LE, from 1), source timestamp (i64 LE, ns since the epoch), then
//! the 16-byte publisher GID preceded by its length (0x10), as zenoh-ext serialises them.

pub const ATTACHMENT_LEN: usize = 33;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    pub sequence: i64,
    pub timestamp_ns: i64,
    pub gid: [u8; 16],
}

impl Attachment {
    pub fn to_bytes(&self) -> [u8; ATTACHMENT_LEN] {
        let mut b = [0u8; ATTACHMENT_LEN];
        b[..8].copy_from_slice(&self.sequence.to_le_bytes());
        b[8..16].copy_from_slice(&self.timestamp_ns.to_le_bytes());
        b[16] = 16;
        b[17..].copy_from_slice(&self.gid);
        b
    }

    pub fn parse(b: &[u8]) -> Option<Attachment> {
        if b.len() != ATTACHMENT_LEN || b[16] != 16 {
            return None;
        }
        let mut gid = [0u8; 16];
        gid.copy_from_slice(&b[17..]);
        Some(Attachment {
            sequence: i64::from_le_bytes(b[..8].try_into().ok()?),
            timestamp_ns: i64::from_le_bytes(b[8..16].try_into().ok()?),
            gid,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_refuses_other_shapes() {
        let a = Attachment {
            sequence: 1,
            timestamp_ns: 1_700_000_000_000_000_000,
            gid: [7; 16],
        };
        let b = a.to_bytes();
        assert_eq!(b[16], 0x10);
        assert_eq!(Attachment::parse(&b), Some(a));
        assert_eq!(Attachment::parse(&b[..32]), None);
        let mut bad = b;
        bad[16] = 15;
        assert_eq!(Attachment::parse(&bad), None);
    }
}
