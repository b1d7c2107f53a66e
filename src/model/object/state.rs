//! A state of an object-factored domain: the known part and one value per object.

use super::*;

/// Most objects a derived state holds.
pub const MAX_OBJECTS: usize = 16;

/// An object's value: an index into its domain (at most 65,536 values, so that a map cell of
/// a large grid fits).
pub type Value = u16;

/// A state of a derived model: the known part and the values of the model's objects (in group
/// order). Small and `Copy`, so exact computations can hold many.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjState<K> {
    pub(super) known: K,
    pub(super) len: u8,
    pub(super) vals: [Value; MAX_OBJECTS],
}

impl<K: Copy> ObjState<K> {
    /// A state from its known part and object values (at most [`MAX_OBJECTS`]).
    pub fn new(known: K, values: &[Value]) -> Self {
        assert!(values.len() <= MAX_OBJECTS, "at most {MAX_OBJECTS} objects");
        let mut vals = [0; MAX_OBJECTS];
        vals[..values.len()].copy_from_slice(values);
        Self {
            known,
            len: values.len() as u8,
            vals,
        }
    }
    /// The known part.
    pub fn known(&self) -> &K {
        &self.known
    }
    /// The objects' values, in group order.
    pub fn values(&self) -> &[Value] {
        &self.vals[..self.len as usize]
    }
    /// The same objects with another known part.
    pub fn with_known(mut self, known: K) -> Self {
        self.known = known;
        self
    }
    /// Object `j` (a position in the group) set to `v`.
    pub fn with_value(mut self, j: usize, v: Value) -> Self {
        self.vals[j] = v;
        self
    }
    pub(super) fn values_mut(&mut self) -> &mut [Value] {
        &mut self.vals[..self.len as usize]
    }
}

impl<K: Debug> Debug for ObjState<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "({:?};", self.known)?;
        for v in &self.vals[..self.len as usize] {
            write!(f, " {v}")?;
        }
        write!(f, ")")
    }
}

impl<K: Serialize> Serialize for ObjState<K> {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Repr<'a, K> {
            known: &'a K,
            values: &'a [Value],
        }
        Repr {
            known: &self.known,
            values: &self.vals[..self.len as usize],
        }
        .serialize(ser)
    }
}

impl<'de, K: Copy + Deserialize<'de>> Deserialize<'de> for ObjState<K> {
    fn deserialize<De: serde::Deserializer<'de>>(de: De) -> std::result::Result<Self, De::Error> {
        #[derive(Deserialize)]
        struct Repr<K> {
            known: K,
            values: Vec<Value>,
        }
        let r = Repr::<K>::deserialize(de)?;
        if r.values.len() > MAX_OBJECTS {
            return Err(serde::de::Error::custom(format!(
                "a state of {} objects: allowed at most {MAX_OBJECTS}",
                r.values.len()
            )));
        }
        Ok(Self::new(r.known, &r.values))
    }
}

/// A bit-vector reading of a group (bit `k` for the group's `k`-th object) moved to the
/// objects' own bits, for [`ObjectDomain::place`].
pub fn scatter_bits(group: &[usize], z: u64) -> u64 {
    group
        .iter()
        .enumerate()
        .fold(0, |acc, (k, &o)| acc | (((z >> k) & 1) << o))
}
