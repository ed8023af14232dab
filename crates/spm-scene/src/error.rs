//! The one error type of the crate: an invalid scene input, named by its key.

/// An invalid scene input; every variant names the offending key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// A parameter out of its admissible range (`key` is its dotted path in a scene file):
    /// "`key` = `value`: expected `expected`".
    #[error("{key} = {value}: expected {expected}")]
    Invalid {
        key: String,
        value: String,
        expected: String,
    },
    /// The scene file does not parse (unknown key, wrong type, …).
    #[error("scene file: {0}")]
    Parse(String),
    /// The material is out of range.
    #[error(transparent)]
    Material(#[from] spm_core::MaterialError),
}

impl SceneError {
    pub(crate) fn invalid(
        key: impl Into<String>,
        value: impl Shown,
        expected: impl Into<String>,
    ) -> Self {
        SceneError::Invalid {
            key: key.into(),
            value: value.shown(),
            expected: expected.into(),
        }
    }
}

/// A value as a [`SceneError`] shows it: numbers in the shortest form that reads back
/// ([`spm_core::Num`]: 1e300, not 301 digits), text as it is.
pub(crate) trait Shown {
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        spm_core::Num(*self).to_string()
    }
}

impl Shown for str {
    fn shown(&self) -> String {
        self.to_string()
    }
}

impl Shown for String {
    fn shown(&self) -> String {
        self.clone()
    }
}

impl<T: Shown + ?Sized> Shown for &T {
    fn shown(&self) -> String {
        (**self).shown()
    }
}

macro_rules! shown_as_display {
    ($($t:ty),*) => {$(
        impl Shown for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
shown_as_display!(i32, i64, u32, u64, usize);
