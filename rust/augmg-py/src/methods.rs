//! The shape every wrapper class's one `#[pymethods]` block shares: thin getters that read the
//! wrapped core value, written once as a table.

/// The one `#[pymethods]` block of a class `$class { inner: M, .. }`: the methods as written,
/// then one `#[getter]` per line of a leading `getters(inner) { /// doc  name: Type = expr; }`
/// table (`expr` sees `inner = &self.inner`; the doc comments stay the getter's), then the
/// items in `{ .. }` after the class name (the generated methods of `persisted_pymethods!`).
macro_rules! class_methods {
    (impl $class:ident; $($rest:tt)*) => {
        $crate::methods::class_methods! { impl $class {} $($rest)* }
    };
    (
        impl $class:ident { $($extra:tt)* }
        getters($inner:ident) { $($(#[$doc:meta])* $name:ident: $ty:ty = $value:expr;)* }
        $($methods:tt)*
    ) => {
        #[::pyo3::pymethods]
        impl $class {
            $($methods)*

            $(
                $(#[$doc])*
                #[getter]
                fn $name(&self) -> $ty {
                    let $inner = &self.inner;
                    $value
                }
            )*

            $($extra)*
        }
    };
    (impl $class:ident { $($extra:tt)* } $($methods:tt)*) => {
        #[::pyo3::pymethods]
        impl $class {
            $($methods)*

            $($extra)*
        }
    };
}

pub(crate) use class_methods;
