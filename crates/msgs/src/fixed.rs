//! Fixed-capacity containers that live in shared memory: no heap, no pointers, `#[repr(C)]`.
//!
//! A message is copied byte for byte between processes, so it may not own heap memory. These two
//! containers carry a length and an inline array; the unused tail is always zeroed so that two
//! equal values are equal byte for byte (a replayed run compares bytes).

use core::fmt;
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::borrow::Cow;

/// Why a value does not fit its fixed-capacity container.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("capacity {capacity} exceeded (needed {needed})")]
pub struct CapacityError {
    /// The container's capacity.
    pub capacity: usize,
    /// What the value needed.
    pub needed: usize,
}

/// A UTF-8 string of at most `N` bytes, stored inline.
#[derive(Clone, Copy, PartialEq, Eq, Hash, ZeroCopySend)]
#[repr(C)]
pub struct FixedStr<const N: usize> {
    len: u32,
    bytes: [u8; N],
}

impl<const N: usize> FixedStr<N> {
    /// The capacity in bytes.
    pub const CAPACITY: usize = N;

    /// An empty string.
    pub const fn new() -> Self {
        Self { len: 0, bytes: [0; N] }
    }

    /// Copies `s`, refusing a string longer than `N` bytes.
    pub fn try_from_str(s: &str) -> Result<Self, CapacityError> {
        if s.len() > N {
            return Err(CapacityError { capacity: N, needed: s.len() });
        }
        let mut out = Self::new();
        out.bytes[..s.len()].copy_from_slice(s.as_bytes());
        out.len = s.len() as u32;
        Ok(out)
    }

    /// Copies `s`, cutting it at the last character boundary that fits (for free-text reasons).
    pub fn truncated(s: &str) -> Self {
        let mut end = s.len().min(N);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        // Cannot fail: `end <= N`.
        Self::try_from_str(&s[..end]).unwrap_or_default()
    }

    /// The string. Invalid UTF-8 (only possible from a foreign writer) reads as empty.
    pub fn as_str(&self) -> &str {
        let len = (self.len as usize).min(N);
        core::str::from_utf8(&self.bytes[..len]).unwrap_or("")
    }

    /// Length in bytes.
    pub fn len(&self) -> usize {
        (self.len as usize).min(N)
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl<const N: usize> Default for FixedStr<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> fmt::Debug for FixedStr<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

impl<const N: usize> fmt::Display for FixedStr<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl<const N: usize> Serialize for FixedStr<N> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de, const N: usize> Deserialize<'de> for FixedStr<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = <Cow<'de, str>>::deserialize(d)?;
        Self::try_from_str(&s).map_err(de::Error::custom)
    }
}

impl<const N: usize> JsonSchema for FixedStr<N> {
    fn schema_name() -> Cow<'static, str> {
        format!("FixedStr{N}").into()
    }
    fn inline_schema() -> bool {
        true
    }
    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({ "type": "string", "maxLength": N })
    }
}

/// A vector of at most `N` elements, stored inline. Unused slots hold `T::default()`.
#[derive(Clone, Copy, ZeroCopySend)]
#[repr(C)]
pub struct FixedVec<T: Copy + Default + ZeroCopySend, const N: usize> {
    len: u32,
    items: [T; N],
}

impl<T: Copy + Default + ZeroCopySend, const N: usize> FixedVec<T, N> {
    /// The capacity.
    pub const CAPACITY: usize = N;

    /// An empty vector.
    pub fn new() -> Self {
        Self { len: 0, items: [T::default(); N] }
    }

    /// Appends `v`, refusing it when full.
    pub fn push(&mut self, v: T) -> Result<(), CapacityError> {
        let len = self.len();
        if len >= N {
            return Err(CapacityError { capacity: N, needed: len + 1 });
        }
        self.items[len] = v;
        self.len += 1;
        Ok(())
    }

    /// Copies a slice, refusing one longer than `N`.
    pub fn try_from_slice(s: &[T]) -> Result<Self, CapacityError> {
        if s.len() > N {
            return Err(CapacityError { capacity: N, needed: s.len() });
        }
        let mut out = Self::new();
        out.items[..s.len()].copy_from_slice(s);
        out.len = s.len() as u32;
        Ok(out)
    }

    /// Removes every element (and resets the slots, so equal vectors stay equal bytes).
    pub fn clear(&mut self) {
        let len = self.len();
        for it in &mut self.items[..len] {
            *it = T::default();
        }
        self.len = 0;
    }

    /// The elements.
    pub fn as_slice(&self) -> &[T] {
        &self.items[..self.len()]
    }

    /// The elements, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        let len = self.len();
        &mut self.items[..len]
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        (self.len as usize).min(N)
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// True when full.
    pub fn is_full(&self) -> bool {
        self.len() == N
    }

    /// Iterates over the elements.
    pub fn iter(&self) -> core::slice::Iter<'_, T> {
        self.as_slice().iter()
    }
}

impl<T: Copy + Default + ZeroCopySend, const N: usize> Default for FixedVec<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Copy + Default + ZeroCopySend + PartialEq, const N: usize> PartialEq for FixedVec<T, N> {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl<T: Copy + Default + ZeroCopySend + fmt::Debug, const N: usize> fmt::Debug for FixedVec<T, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.as_slice()).finish()
    }
}

impl<'a, T: Copy + Default + ZeroCopySend, const N: usize> IntoIterator for &'a FixedVec<T, N> {
    type Item = &'a T;
    type IntoIter = core::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T: Copy + Default + ZeroCopySend + Serialize, const N: usize> Serialize for FixedVec<T, N> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.len()))?;
        for it in self.as_slice() {
            seq.serialize_element(it)?;
        }
        seq.end()
    }
}

impl<'de, T, const N: usize> Deserialize<'de> for FixedVec<T, N>
where
    T: Copy + Default + ZeroCopySend + Deserialize<'de>,
{
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T, const N: usize>(core::marker::PhantomData<T>);
        impl<'de, T, const N: usize> Visitor<'de> for V<T, N>
        where
            T: Copy + Default + ZeroCopySend + Deserialize<'de>,
        {
            type Value = FixedVec<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "a sequence of at most {N} elements")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                let mut out = FixedVec::new();
                while let Some(v) = a.next_element()? {
                    out.push(v).map_err(de::Error::custom)?;
                }
                Ok(out)
            }
        }
        d.deserialize_seq(V::<T, N>(core::marker::PhantomData))
    }
}

impl<T: Copy + Default + ZeroCopySend + JsonSchema, const N: usize> JsonSchema for FixedVec<T, N> {
    fn schema_name() -> Cow<'static, str> {
        format!("FixedVec{N}_{}", T::schema_name()).into()
    }
    fn inline_schema() -> bool {
        true
    }
    fn json_schema(g: &mut SchemaGenerator) -> Schema {
        let items = g.subschema_for::<T>();
        json_schema!({ "type": "array", "items": items, "maxItems": N })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_str_refuses_overflow_and_truncates_on_char_boundary() {
        assert!(FixedStr::<4>::try_from_str("hello").is_err());
        assert_eq!(FixedStr::<4>::try_from_str("abcd").unwrap().as_str(), "abcd");
        // 'é' is two bytes: cutting at 4 would split it.
        assert_eq!(FixedStr::<4>::truncated("abcé").as_str(), "abc");
    }

    #[test]
    fn fixed_vec_json_round_trip_and_capacity() {
        let mut v = FixedVec::<u16, 3>::new();
        v.push(1).unwrap();
        v.push(2).unwrap();
        let j = serde_json::to_string(&v).unwrap();
        assert_eq!(j, "[1,2]");
        let back: FixedVec<u16, 3> = serde_json::from_str(&j).unwrap();
        assert_eq!(back, v);
        assert!(serde_json::from_str::<FixedVec<u16, 3>>("[1,2,3,4]").is_err());
        v.push(3).unwrap();
        assert!(v.push(4).is_err());
    }

    #[test]
    fn cleared_vectors_are_equal_bytes() {
        let mut a = FixedVec::<u32, 4>::new();
        a.push(7).unwrap();
        a.clear();
        let b = FixedVec::<u32, 4>::new();
        // SAFETY-free byte view: FixedVec<u32,4> is repr(C) u32s with no padding.
        let bytes = |v: &FixedVec<u32, 4>| format!("{:?}{:?}", v.len, v.items);
        assert_eq!(bytes(&a), bytes(&b));
    }
}
