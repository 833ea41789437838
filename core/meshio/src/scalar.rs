//! Numeric sample types of the binary mesh formats (PLY properties, VTK
//! DataArrays), their sizes and their decoding from bytes.

/// One numeric sample type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    /// Bytes per value.
    pub(crate) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    /// Decodes one value from the first `size()` bytes of `b`, in the given
    /// byte order; `None` when `b` is shorter than that.
    pub(crate) fn decode(self, b: &[u8], big_endian: bool) -> Option<f64> {
        macro_rules! num {
            ($t:ty, $n:literal) => {{
                let a: [u8; $n] = b.get(..$n)?.try_into().ok()?;
                if big_endian { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }
            }};
        }
        Some(match self {
            Scalar::I8 => f64::from(num!(i8, 1)),
            Scalar::U8 => f64::from(num!(u8, 1)),
            Scalar::I16 => f64::from(num!(i16, 2)),
            Scalar::U16 => f64::from(num!(u16, 2)),
            Scalar::I32 => f64::from(num!(i32, 4)),
            Scalar::U32 => f64::from(num!(u32, 4)),
            Scalar::I64 => num!(i64, 8) as f64,
            Scalar::U64 => num!(u64, 8) as f64,
            Scalar::F32 => f64::from(num!(f32, 4)),
            Scalar::F64 => num!(f64, 8),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::Scalar;

    #[test]
    fn decodes_both_byte_orders() {
        assert_eq!(Scalar::I16.decode(&[0xff, 0xfe], false), Some(f64::from(i16::from_le_bytes([0xff, 0xfe]))));
        assert_eq!(Scalar::U16.decode(&[0x01, 0x02], true), Some(258.0));
        assert_eq!(Scalar::F32.decode(&1.5f32.to_be_bytes(), true), Some(1.5));
        assert_eq!(Scalar::F64.decode(&[0; 4], false), None);
    }
}
