//! The ASPRS class table (`config/las_classes.toml`): what each LAS classification
//! code contributes to fusion. Pure parsing; loading is in [`super::read`].

use crate::fusion::PointLabel;
use serde::Deserialize;
use terrain::catalogue::SurfaceCatalogue;

/// The shipped table.
pub const DEFAULT_CLASSES_TOML: &str = include_str!("../../../config/las_classes.toml");

/// What points of one class do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClassUse {
    /// Not used.
    Drop,
    /// Used with this label.
    Label(PointLabel),
}

/// The table: one use per classification code (0–255).
#[derive(Debug, Clone, PartialEq)]
pub struct ClassTable {
    uses: Vec<ClassUse>,
    names: Vec<Option<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TableFile {
    default: UseName,
    #[serde(default)]
    class: Vec<Entry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    code: u8,
    #[serde(default)]
    name: Option<String>,
    #[serde(rename = "use")]
    use_: UseName,
    #[serde(default)]
    surface: Option<String>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum UseName {
    Surface,
    Obstruction,
    Geometry,
    Drop,
}

/// Why a class table was refused (the caller adds the file name).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClassTableError {
    /// Not valid TOML for the table.
    #[error("class table: {0}")]
    Parse(String),
    /// An entry is inconsistent.
    #[error("class table entry code {code}: {problem}")]
    Invalid {
        /// The classification code.
        code: u8,
        /// What is wrong.
        problem: String,
    },
}

impl ClassTable {
    /// Parses a table, resolving surface names against `catalogue`.
    pub fn from_toml(text: &str, catalogue: &SurfaceCatalogue) -> Result<Self, ClassTableError> {
        let file: TableFile =
            toml::from_str(text).map_err(|e| ClassTableError::Parse(e.to_string()))?;
        let default = match file.default {
            UseName::Surface => {
                return Err(ClassTableError::Parse(
                    "`default` cannot be `surface` (it names no surface)".into(),
                ))
            }
            u => simple_use(u),
        };
        let mut uses = vec![default; 256];
        let mut names = vec![None; 256];
        let mut seen = [false; 256];
        for e in &file.class {
            let k = usize::from(e.code);
            let bad = |problem: String| ClassTableError::Invalid {
                code: e.code,
                problem,
            };
            if seen[k] {
                return Err(bad("listed twice".into()));
            }
            seen[k] = true;
            uses[k] = match (e.use_, &e.surface) {
                (UseName::Surface, Some(name)) => {
                    let s = catalogue
                        .iter()
                        .find(|s| s.name.eq_ignore_ascii_case(name))
                        .ok_or_else(|| {
                            bad(format!("surface `{name}` is not in the surface catalogue"))
                        })?;
                    ClassUse::Label(PointLabel::Surface(s.id))
                }
                (UseName::Surface, None) => {
                    return Err(bad("`use = \"surface\"` needs `surface = NAME`".into()))
                }
                (u, Some(_)) => {
                    return Err(bad(format!(
                        "`surface` is only allowed with `use = \"surface\"` (use is {})",
                        use_name(u)
                    )))
                }
                (u, None) => simple_use(u),
            };
            names[k] = e.name.clone();
        }
        Ok(Self { uses, names })
    }

    /// The shipped table against `catalogue`.
    pub fn builtin(catalogue: &SurfaceCatalogue) -> Result<Self, ClassTableError> {
        Self::from_toml(DEFAULT_CLASSES_TOML, catalogue)
    }

    /// What points of classification `code` do.
    #[inline]
    pub fn use_of(&self, code: u8) -> ClassUse {
        self.uses[usize::from(code)]
    }

    /// The table's name for `code`, if it gives one.
    pub fn name_of(&self, code: u8) -> Option<&str> {
        self.names[usize::from(code)].as_deref()
    }
}

fn simple_use(u: UseName) -> ClassUse {
    match u {
        UseName::Obstruction => ClassUse::Label(PointLabel::Obstruction),
        UseName::Drop => ClassUse::Drop,
        UseName::Geometry | UseName::Surface => ClassUse::Label(PointLabel::Unlabelled),
    }
}

fn use_name(u: UseName) -> &'static str {
    match u {
        UseName::Surface => "surface",
        UseName::Obstruction => "obstruction",
        UseName::Geometry => "geometry",
        UseName::Drop => "drop",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_table() {
        let cat = SurfaceCatalogue::builtin();
        let t = ClassTable::builtin(&cat).unwrap();
        assert_eq!(t.use_of(2), ClassUse::Label(PointLabel::Surface(3)));
        assert_eq!(t.use_of(3), ClassUse::Label(PointLabel::Surface(4)));
        assert_eq!(t.use_of(11), ClassUse::Label(PointLabel::Surface(1)));
        assert_eq!(t.use_of(6), ClassUse::Label(PointLabel::Obstruction));
        assert_eq!(t.use_of(5), ClassUse::Label(PointLabel::Obstruction));
        assert_eq!(t.use_of(7), ClassUse::Drop);
        assert_eq!(t.use_of(200), ClassUse::Label(PointLabel::Unlabelled));
        assert_eq!(t.name_of(2), Some("ground"));
    }

    #[test]
    fn errors_name_the_entry() {
        let cat = SurfaceCatalogue::builtin();
        let e = ClassTable::from_toml(
            "default = \"drop\"\n[[class]]\ncode = 2\nuse = \"surface\"\nsurface = \"lava\"\n",
            &cat,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("code 2") && e.contains("lava"), "{e}");
        let e = ClassTable::from_toml(
            "default = \"drop\"\n[[class]]\ncode = 2\nuse = \"drop\"\n[[class]]\ncode = 2\nuse = \"drop\"\n",
            &cat,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("twice"), "{e}");
        assert!(ClassTable::from_toml("default = \"surface\"\n", &cat).is_err());
        assert!(ClassTable::from_toml("default = \"bogus\"\n", &cat).is_err());
    }
}
