//! Report helpers: serialisation shapes shared by the JSON and CSV outputs.

use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

/// Serialises `(name, value)` pairs as a map that keeps their order.
pub fn named_map<S: Serializer, T: Serialize>(
    pairs: &[(String, T)],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    let mut map = serializer.serialize_map(Some(pairs.len()))?;
    for (name, value) in pairs {
        map.serialize_entry(name, value)?;
    }
    map.end()
}

/// Serialises optional `(name, value)` pairs as an ordered map, or null.
pub fn named_map_opt<S: Serializer, T: Serialize>(
    pairs: &Option<Vec<(String, T)>>,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    match pairs {
        Some(pairs) => named_map(pairs, serializer),
        None => serializer.serialize_none(),
    }
}
