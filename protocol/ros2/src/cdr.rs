//! CDR (XCDR1, little-endian) as ROS 2 serialises messages: a 4-byte encapsulation header
//! `00 01 00 00`, then each primitive aligned to its size counted from the end of the header.
//! Strings are a `u32` length that includes the terminating NUL, sequences a `u32` count.
//!
//! The reader trusts nothing: every length is checked against the bytes left, so a hostile
//! count costs an error, not an allocation.

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    #[error("payload of {0} bytes is shorter than the 4-byte CDR header")]
    NoHeader(usize),
    #[error("encapsulation {0:02x?} is not little-endian plain CDR (00 01)")]
    Encapsulation([u8; 2]),
    #[error("truncated: needed {needed} bytes at offset {at}, {left} left")]
    Truncated {
        at: usize,
        needed: usize,
        left: usize,
    },
    #[error("a string is not NUL-terminated UTF-8")]
    BadString,
    #[error("{0} bytes after the message")]
    Trailing(usize),
}

/// Writes one message.
#[derive(Debug)]
pub struct Writer {
    buf: Vec<u8>,
}

impl Default for Writer {
    fn default() -> Self {
        Writer::new()
    }
}

impl Writer {
    pub fn new() -> Writer {
        Writer {
            buf: CDR_LE.to_vec(),
        }
    }

    pub fn finish(self) -> Vec<u8> {
        self.buf
    }

    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }

    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    pub fn bytes(&mut self, v: &[u8]) {
        self.u32(v.len() as u32);
        self.buf.extend_from_slice(v);
    }
    pub fn f32s(&mut self, v: &[f32]) {
        self.u32(v.len() as u32);
        for x in v {
            self.f32(*x);
        }
    }
    pub fn f64_array(&mut self, v: &[f64]) {
        for x in v {
            self.f64(*x);
        }
    }
}

/// Reads one message.
#[derive(Debug)]
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Checks the header; the body follows.
    pub fn new(data: &'a [u8]) -> Result<Reader<'a>, CdrError> {
        if data.len() < 4 {
            return Err(CdrError::NoHeader(data.len()));
        }
        if data[..2] != CDR_LE[..2] {
            return Err(CdrError::Encapsulation([data[0], data[1]]));
        }
        Ok(Reader { data, pos: 4 })
    }

    /// The whole payload was read (up to 3 bytes of final padding are allowed).
    pub fn finish(self) -> Result<(), CdrError> {
        match self.data.len() - self.pos {
            0..=3 => Ok(()),
            n => Err(CdrError::Trailing(n)),
        }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], CdrError> {
        let left = self.data.len() - self.pos;
        if n > left {
            return Err(CdrError::Truncated {
                at: self.pos,
                needed: n,
                left,
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn align(&mut self, n: usize) -> Result<(), CdrError> {
        let pad = (n - (self.pos - 4) % n) % n;
        self.take(pad).map(|_| ())
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], CdrError> {
        self.align(N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    pub fn u8(&mut self) -> Result<u8, CdrError> {
        Ok(self.take(1)?[0])
    }
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        Ok(i32::from_le_bytes(self.array()?))
    }
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn f32(&mut self) -> Result<f32, CdrError> {
        Ok(f32::from_le_bytes(self.array()?))
    }
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        Ok(f64::from_le_bytes(self.array()?))
    }

    /// A count of `size`-byte elements that must fit in what is left.
    fn count(&mut self, size: usize) -> Result<usize, CdrError> {
        let n = self.u32()? as usize;
        let left = self.data.len() - self.pos;
        if n.saturating_mul(size) > left {
            return Err(CdrError::Truncated {
                at: self.pos,
                needed: n.saturating_mul(size),
                left,
            });
        }
        Ok(n)
    }

    pub fn string(&mut self) -> Result<String, CdrError> {
        let n = self.count(1)?;
        let raw = self.take(n)?;
        match raw.split_last() {
            Some((0, text)) => std::str::from_utf8(text)
                .map(str::to_string)
                .map_err(|_| CdrError::BadString),
            // Some writers send an empty string as length 0.
            None => Ok(String::new()),
            _ => Err(CdrError::BadString),
        }
    }
    pub fn bytes(&mut self) -> Result<Vec<u8>, CdrError> {
        let n = self.count(1)?;
        Ok(self.take(n)?.to_vec())
    }
    pub fn f32s(&mut self) -> Result<Vec<f32>, CdrError> {
        let n = self.count(4)?;
        (0..n).map(|_| self.f32()).collect()
    }
    pub fn f64_array<const N: usize>(&mut self) -> Result<[f64; N], CdrError> {
        let mut a = [0.0; N];
        for x in a.iter_mut() {
            *x = self.f64()?;
        }
        Ok(a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_after_the_header() {
        let mut w = Writer::new();
        w.u8(1);
        w.f64(2.0);
        let b = w.finish();
        // 4 header + 1 + 7 padding + 8.
        assert_eq!(b.len(), 20);
        let mut r = Reader::new(&b).unwrap();
        assert_eq!(r.u8().unwrap(), 1);
        assert_eq!(r.f64().unwrap(), 2.0);
        r.finish().unwrap();
    }

    #[test]
    fn hostile_lengths_are_errors_not_allocations() {
        let mut w = Writer::new();
        w.u32(u32::MAX);
        let b = w.finish();
        assert!(matches!(
            Reader::new(&b).unwrap().f32s(),
            Err(CdrError::Truncated { .. })
        ));
        assert!(Reader::new(&b).unwrap().string().is_err());
        assert!(matches!(
            Reader::new(&[0, 0, 0, 0]),
            Err(CdrError::Encapsulation(_))
        ));
        assert!(matches!(Reader::new(&[0, 1]), Err(CdrError::NoHeader(2))));
    }

    #[test]
    fn strings_carry_their_nul() {
        let mut w = Writer::new();
        w.string("base_scan");
        let b = w.finish();
        assert_eq!(&b[4..8], &10u32.to_le_bytes());
        assert_eq!(b.last(), Some(&0));
        assert_eq!(Reader::new(&b).unwrap().string().unwrap(), "base_scan");
    }
}
