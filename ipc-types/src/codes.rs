//! Enums carried as stable integer codes (route events and outcomes, direction,
//! pose quality), written once: [`wire_enum!`] gives each the same `ALL`,
//! `code()`, `from_code()` and, where names are given, `name()`.

/// Defines a `#[repr($repr)]` enum whose variants have stable wire codes, with
/// `ALL` (every variant, in the order given), `code()` and `from_code()` (`None`
/// for unknown codes); when every variant is given a `=> "name"`, also `name()`
/// (the lower-case name tools print).
macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident: $repr:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $code:literal => $text:literal, )+
        }
    ) => {
        $crate::codes::wire_enum!($(#[$meta])* pub enum $name: $repr {
            $( $(#[$vmeta])* $variant = $code, )+
        });
        impl $name {
            /// Lower-case name (`snake_case`), as tools and `vctp plan` print it.
            pub fn name(self) -> &'static str {
                match self {
                    $( $name::$variant => $text, )+
                }
            }
        }
    };
    (
        $(#[$meta:meta])*
        pub enum $name:ident: $repr:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $code:literal, )+
        }
    ) => {
        $(#[$meta])*
        #[repr($repr)]
        pub enum $name {
            $( $(#[$vmeta])* $variant = $code, )+
        }
        impl $name {
            /// Every value, in code order.
            pub const ALL: [$name; [$($code),+].len()] = [$($name::$variant),+];

            /// The wire code.
            pub fn code(self) -> $repr {
                self as $repr
            }

            /// Decodes a wire code; `None` for unknown codes.
            pub fn from_code(code: $repr) -> Option<Self> {
                Self::ALL.into_iter().find(|v| v.code() == code)
            }
        }
    };
}

pub(crate) use wire_enum;
