//! The value streams of a PLY body: binary (either byte order) and ASCII.
//! Offsets are relative to the start of the body.

use super::header::Scalar;

#[derive(Clone, Copy, Debug)]
pub enum DataError {
    /// The data ends at this offset.
    End(usize),
    /// This token is not a number.
    Bad { start: usize, end: usize },
    /// This list length is not a count.
    NotCount { start: usize, end: usize },
}

pub trait Source {
    const BINARY: bool;
    fn offset(&self) -> usize;
    fn remaining(&self) -> usize;
    /// Moves past white space before the next value (ASCII), so `offset`
    /// is where that value starts.
    fn skip_blanks(&mut self) {}
    fn value(&mut self, ty: Scalar) -> Result<f64, DataError>;
    /// A list length.
    fn count(&mut self, ty: Scalar) -> Result<usize, DataError> {
        let start = self.offset();
        let v = self.value(ty)?;
        if v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64 {
            Ok(v as usize)
        } else {
            Err(DataError::NotCount {
                start,
                end: self.offset(),
            })
        }
    }
    fn skip_list(&mut self, count: Scalar, item: Scalar) -> Result<(), DataError>;
    /// Skips `count` records of `size` bytes where records have a fixed
    /// size (binary); `None` where they do not (ASCII).
    fn skip_fixed_records(&mut self, count: u64, size: usize) -> Option<Result<(), DataError>>;
    /// Bytes left after the last element that are not just white space.
    fn trailing(&self) -> usize;
}

pub trait ByteOrder {
    fn u16(b: [u8; 2]) -> u16;
    fn u32(b: [u8; 4]) -> u32;
    fn u64(b: [u8; 8]) -> u64;
}

pub struct LittleEndian;
pub struct BigEndian;

impl ByteOrder for LittleEndian {
    fn u16(b: [u8; 2]) -> u16 {
        u16::from_le_bytes(b)
    }
    fn u32(b: [u8; 4]) -> u32 {
        u32::from_le_bytes(b)
    }
    fn u64(b: [u8; 8]) -> u64 {
        u64::from_le_bytes(b)
    }
}

impl ByteOrder for BigEndian {
    fn u16(b: [u8; 2]) -> u16 {
        u16::from_be_bytes(b)
    }
    fn u32(b: [u8; 4]) -> u32 {
        u32::from_be_bytes(b)
    }
    fn u64(b: [u8; 8]) -> u64 {
        u64::from_be_bytes(b)
    }
}

pub struct Binary<'a, E> {
    data: &'a [u8],
    pos: usize,
    order: std::marker::PhantomData<E>,
}

impl<'a, E> Binary<'a, E> {
    pub fn new(data: &'a [u8]) -> Self {
        Binary {
            data,
            pos: 0,
            order: std::marker::PhantomData,
        }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], DataError> {
        let bytes = self
            .data
            .get(self.pos..self.pos + N)
            .and_then(|b| <[u8; N]>::try_from(b).ok())
            .ok_or(DataError::End(self.data.len()))?;
        self.pos += N;
        Ok(bytes)
    }
}

impl<E: ByteOrder> Source for Binary<'_, E> {
    const BINARY: bool = true;

    fn offset(&self) -> usize {
        self.pos
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    #[inline]
    fn value(&mut self, ty: Scalar) -> Result<f64, DataError> {
        Ok(match ty {
            Scalar::I8 => self.take::<1>()?[0] as i8 as f64,
            Scalar::U8 => self.take::<1>()?[0] as f64,
            Scalar::I16 => E::u16(self.take()?) as i16 as f64,
            Scalar::U16 => E::u16(self.take()?) as f64,
            Scalar::I32 => E::u32(self.take()?) as i32 as f64,
            Scalar::U32 => E::u32(self.take()?) as f64,
            Scalar::F32 => f32::from_bits(E::u32(self.take()?)) as f64,
            Scalar::F64 => f64::from_bits(E::u64(self.take()?)),
        })
    }

    fn skip_list(&mut self, count: Scalar, item: Scalar) -> Result<(), DataError> {
        let n = self.count(count)?;
        self.skip_bytes(n.saturating_mul(item.size()))
    }

    fn skip_fixed_records(&mut self, count: u64, size: usize) -> Option<Result<(), DataError>> {
        let n = usize::try_from(count)
            .unwrap_or(usize::MAX)
            .saturating_mul(size);
        Some(self.skip_bytes(n))
    }

    fn trailing(&self) -> usize {
        self.remaining()
    }
}

impl<E> Binary<'_, E> {
    fn skip_bytes(&mut self, n: usize) -> Result<(), DataError> {
        if n > self.data.len() - self.pos {
            return Err(DataError::End(self.data.len()));
        }
        self.pos += n;
        Ok(())
    }
}

pub struct Ascii<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Ascii<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Ascii { data, pos: 0 }
    }

    fn token(&mut self) -> Result<(usize, usize), DataError> {
        let d = self.data;
        let mut i = self.pos;
        while i < d.len() && d[i].is_ascii_whitespace() {
            i += 1;
        }
        let start = i;
        while i < d.len() && !d[i].is_ascii_whitespace() {
            i += 1;
        }
        self.pos = i;
        if start == i {
            return Err(DataError::End(d.len()));
        }
        Ok((start, i))
    }
}

/// A decimal integer of up to 18 digits, the common case of PLY indices and
/// counts, without going through the float parser.
fn parse_small_integer(t: &[u8]) -> Option<f64> {
    let (negative, digits) = match t.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, t),
    };
    if digits.is_empty() || digits.len() > 18 || !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let v = digits
        .iter()
        .fold(0i64, |acc, &d| acc * 10 + i64::from(d - b'0'));
    Some(if negative { -v } else { v } as f64)
}

impl Source for Ascii<'_> {
    const BINARY: bool = false;

    fn offset(&self) -> usize {
        self.pos
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    fn skip_blanks(&mut self) {
        let rest = &self.data[self.pos..];
        self.pos += rest.iter().take_while(|b| b.is_ascii_whitespace()).count();
    }

    fn value(&mut self, _ty: Scalar) -> Result<f64, DataError> {
        let (start, end) = self.token()?;
        let t = &self.data[start..end];
        parse_small_integer(t)
            .or_else(|| std::str::from_utf8(t).ok()?.parse::<f64>().ok())
            .ok_or(DataError::Bad { start, end })
    }

    fn skip_list(&mut self, count: Scalar, _item: Scalar) -> Result<(), DataError> {
        let n = self.count(count)?;
        for _ in 0..n {
            self.token()?;
        }
        Ok(())
    }

    fn skip_fixed_records(&mut self, _count: u64, _size: usize) -> Option<Result<(), DataError>> {
        None
    }

    fn trailing(&self) -> usize {
        let rest = &self.data[self.pos..];
        let lead = rest.iter().take_while(|b| b.is_ascii_whitespace()).count();
        rest.len() - lead
    }
}
