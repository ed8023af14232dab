//! Item 10: the operator store under an unwritable directory, a killed save, a rewritten
//! header key and another version's entry.
