//! Layout description and introspection of the message types.
//!
//! Every message and every struct nested in one is declared through [`c_struct!`],
//! which emits the `#[repr(C)]` Rust type *and* a description of its fields (name,
//! Rust type, offset, size, doc). The C header generator and the `gpsdr` tool read
//! that description, so the header, the printed field names and the Rust type can
//! not drift apart. The offsets themselves are pinned by hand in `tests/layout.rs`.

/// One field of a `#[repr(C)]` struct.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldInfo {
    pub name: &'static str,
    /// The Rust type as written, e.g. `f64`, `[u8; 4]`, `HeaderV1`.
    pub rust_type: &'static str,
    pub offset: usize,
    pub size: usize,
    /// The field's doc comment, one line per `///` line.
    pub doc: &'static str,
}

impl FieldInfo {
    /// Explicit padding: named `_pad…`, always zero, not shown by the tools.
    pub fn is_padding(&self) -> bool {
        self.name.starts_with('_')
    }
}

/// A struct whose layout is described field by field.
pub trait Layout {
    /// The Rust type name, e.g. `PoseV1`.
    const RUST_NAME: &'static str;
    /// The C type name, e.g. `gpsdr_pose_v1`.
    const C_NAME: &'static str;
    /// The type's doc comment.
    const DOC: &'static str;
    /// Every field in declaration order, padding included.
    const FIELDS: &'static [FieldInfo];
}

/// A field value, as tools print it.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    U64(u64),
    I64(i64),
    F32(f32),
    F64(f64),
    Bool(bool),
    List(Vec<Value>),
    /// Named fields in declaration order, padding left out.
    Struct(Vec<(&'static str, Value)>),
}

/// Turns a message into a [`Value`] tree for printing.
pub trait Inspect {
    fn inspect(&self) -> Value;
}

macro_rules! inspect_as {
    ($variant:ident($as:ty): $($t:ty),*) => {
        $(impl Inspect for $t {
            fn inspect(&self) -> Value {
                Value::$variant(<$as>::from(*self))
            }
        })*
    };
}
inspect_as!(U64(u64): u8, u16, u32, u64);
inspect_as!(I64(i64): i8, i16, i32, i64);
inspect_as!(F32(f32): f32);
inspect_as!(F64(f64): f64);
inspect_as!(Bool(bool): bool);

impl<T: Inspect, const N: usize> Inspect for [T; N] {
    fn inspect(&self) -> Value {
        Value::List(self.iter().map(Inspect::inspect).collect())
    }
}

/// Declares a `#[repr(C)]`, `ZeroCopySend` struct with its [`Layout`] and [`Inspect`], and
/// zerocopy's `IntoBytes`, `FromBytes` and `Immutable` (its bytes, and a value from any bytes).
///
/// Only doc comments are allowed on fields; every field is `pub`. Padding fields are
/// named `_pad…` and must be written out: the `IntoBytes` derive refuses a struct with
/// implicit padding at compile time, and `tests/layout.rs` checks that the fields tile
/// the struct and pins every offset.
#[macro_export]
#[doc(hidden)]
macro_rules! c_struct {
    (
        $(#[doc = $doc:literal])*
        $(#[type_name($tn:literal)])?
        #[c_name($cname:literal)]
        pub struct $name:ident {
            $( $(#[doc = $fdoc:literal])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        #[repr(C)]
        #[derive(
            Debug,
            Clone,
            Copy,
            PartialEq,
            Default,
            ZeroCopySend,
            ::zerocopy::IntoBytes,
            ::zerocopy::FromBytes,
            ::zerocopy::Immutable,
        )]
        $(#[type_name($tn)])?
        pub struct $name {
            $( $(#[doc = $fdoc])* pub $field: $ty, )*
        }

        impl $crate::layout::Layout for $name {
            const RUST_NAME: &'static str = stringify!($name);
            const C_NAME: &'static str = $cname;
            const DOC: &'static str = concat!($($doc, "\n",)*);
            const FIELDS: &'static [$crate::layout::FieldInfo] = &[
                $($crate::layout::FieldInfo {
                    name: stringify!($field),
                    rust_type: stringify!($ty),
                    offset: ::core::mem::offset_of!($name, $field),
                    size: ::core::mem::size_of::<$ty>(),
                    doc: concat!($($fdoc, "\n",)*),
                },)*
            ];
        }

        impl $crate::layout::Inspect for $name {
            fn inspect(&self) -> $crate::layout::Value {
                let mut fields = ::std::vec::Vec::new();
                $(
                    if !stringify!($field).starts_with('_') {
                        fields.push((stringify!($field), $crate::layout::Inspect::inspect(&self.$field)));
                    }
                )*
                $crate::layout::Value::Struct(fields)
            }
        }
    };
}

/// Declares a `u8`- or `u32`-backed set of named constants (an enum or a bit mask) with a
/// table of its names, so the C header and the tools list the same values.
#[macro_export]
#[doc(hidden)]
macro_rules! c_consts {
    (
        $(#[doc = $doc:literal])*
        pub mod $m:ident : $t:ty {
            $( $(#[doc = $cdoc:literal])* $c:ident = $v:expr ),* $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        pub mod $m {
            $( $(#[doc = $cdoc])* pub const $c: $t = $v; )*
            /// Every constant, by name.
            pub const ALL: &[(&str, $t)] = &[$((stringify!($c), $c),)*];
            /// The constant's name, for printing.
            pub fn name(v: $t) -> Option<&'static str> {
                ALL.iter().find(|(_, x)| *x == v).map(|(n, _)| *n)
            }
        }
    };
}
