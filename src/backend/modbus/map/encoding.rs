//! The channel encodings: a register's words ↔ its raw value (16- and 32-bit integers, `f32`,
//! in either word order, rounded and saturated for the integer types) and the raw value ↔ SI
//! (x = c·per_count + offset, in m, Pa or V).

use super::{Table, ValueType};

/// Order of the two registers of a 32-bit value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WordOrder {
    /// High word first (at the lower address).
    HighFirst,
    /// Low word first.
    LowFirst,
}

impl ValueType {
    /// Registers the value occupies.
    pub fn width(self) -> u16 {
        match self {
            Self::U16 | Self::I16 => 1,
            Self::U32 | Self::I32 | Self::F32 => 2,
        }
    }

    fn range(self) -> (f64, f64) {
        match self {
            Self::U16 => (0.0, u16::MAX as f64),
            Self::I16 => (i16::MIN as f64, i16::MAX as f64),
            Self::U32 => (0.0, u32::MAX as f64),
            Self::I32 => (i32::MIN as f64, i32::MAX as f64),
            Self::F32 => (f32::MIN as f64, f32::MAX as f64),
        }
    }
}

impl Table {
    /// Word tables hold registers; bit tables hold coils and discrete inputs.
    pub fn is_word(self) -> bool {
        matches!(self, Self::Input | Self::Holding)
    }
}

/// A register: table, address and type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Register {
    /// Table.
    pub table: Table,
    /// Address of the first word.
    pub address: u16,
    /// Type.
    pub value_type: ValueType,
}

impl Register {
    /// The raw value from its words (`words[0]` at `address`).
    pub fn decode(&self, words: &[u16], order: WordOrder) -> f64 {
        let w0 = words.first().copied().unwrap_or(0);
        let w1 = words.get(1).copied().unwrap_or(0);
        let (hi, lo) = match order {
            WordOrder::HighFirst => (w0, w1),
            WordOrder::LowFirst => (w1, w0),
        };
        let u32v = (u32::from(hi) << 16) | u32::from(lo);
        match self.value_type {
            ValueType::U16 => f64::from(w0),
            ValueType::I16 => f64::from(w0 as i16),
            ValueType::U32 => f64::from(u32v),
            ValueType::I32 => f64::from(u32v as i32),
            ValueType::F32 => f64::from(f32::from_bits(u32v)),
        }
    }

    /// The words of the raw value `raw` (rounded to a count and saturated for integer types).
    pub fn encode(&self, raw: f64, order: WordOrder) -> [u16; 2] {
        let (lo_r, hi_r) = self.value_type.range();
        let c = if raw.is_nan() { 0.0 } else { raw };
        let bits: u32 = match self.value_type {
            ValueType::U16 => c.round().clamp(lo_r, hi_r) as u16 as u32,
            ValueType::I16 => c.round().clamp(lo_r, hi_r) as i16 as u16 as u32,
            ValueType::U32 => c.round().clamp(lo_r, hi_r) as u32,
            ValueType::I32 => c.round().clamp(lo_r, hi_r) as i32 as u32,
            ValueType::F32 => (raw as f32).to_bits(),
        };
        if self.value_type.width() == 1 {
            return [bits as u16, 0];
        }
        let (hi, lo) = ((bits >> 16) as u16, bits as u16);
        match order {
            WordOrder::HighFirst => [hi, lo],
            WordOrder::LowFirst => [lo, hi],
        }
    }
}

/// Raw ↔ SI: x = c·per_count + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaling {
    /// SI units per count.
    pub per_count: f64,
    /// SI offset.
    pub offset: f64,
}

impl Scaling {
    /// SI value of a raw value.
    pub fn to_si(&self, raw: f64) -> f64 {
        raw * self.per_count + self.offset
    }
    /// Raw value of an SI value (not rounded).
    pub fn to_raw(&self, si: f64) -> f64 {
        (si - self.offset) / self.per_count
    }
}

/// A scaled analogue channel.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalogChannel {
    /// Name for messages.
    pub name: String,
    /// Where it lives.
    pub register: Register,
    /// Scaling.
    pub scaling: Scaling,
}

impl AnalogChannel {
    /// Decode the SI value from the words starting at the channel's address.
    pub fn read_si(&self, words: &[u16], order: WordOrder) -> f64 {
        self.scaling.to_si(self.register.decode(words, order))
    }
    /// The words that represent `si` (quantised).
    pub fn encode_si(&self, si: f64, order: WordOrder) -> [u16; 2] {
        self.register.encode(self.scaling.to_raw(si), order)
    }
}
