//! The bag config (`config/bag.toml`): which PointCloud2 field holds the label,
//! and what each label value contributes to fusion (the class table format of
//! `config/las_classes.toml`, [`crate::survey::ClassTable`]). Pure parsing.

use crate::survey::ClassTable;
use terrain::catalogue::SurfaceCatalogue;

/// The shipped example config.
pub const DEFAULT_BAG_TOML: &str = include_str!("../../../../config/bag.toml");

/// A parsed bag config.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BagConfig {
    /// The label field, if the clouds carry one.
    pub label_field: Option<String>,
    /// Label value → fusion evidence (present exactly when `label_field` is).
    pub classes: Option<ClassTable>,
}

impl BagConfig {
    /// Parses a config, resolving surface names against `catalogue`; errors name
    /// the key (the caller adds the file name).
    pub fn from_toml(text: &str, catalogue: &SurfaceCatalogue) -> Result<Self, String> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| e.to_string())?;
        let label_field = match table.remove("label_field") {
            None => None,
            Some(toml::Value::String(s)) if !s.is_empty() => Some(s),
            Some(other) => {
                return Err(format!(
                    "label_field must be a non-empty string, not {other}"
                ))
            }
        };
        let labels = table.remove("labels");
        if let Some(key) = table.keys().next() {
            return Err(format!(
                "unknown key `{key}` (expected label_field and [labels])"
            ));
        }
        let classes = match (&label_field, labels) {
            (Some(_), Some(toml::Value::Table(t))) => {
                let text = toml::to_string(&t).map_err(|e| e.to_string())?;
                Some(
                    ClassTable::from_toml(&text, catalogue)
                        .map_err(|e| format!("[labels]: {e}"))?,
                )
            }
            (Some(_), Some(_)) => return Err("[labels] must be a table".into()),
            (Some(f), None) => {
                return Err(format!(
                    "label_field = {f:?} needs a [labels] table saying what each value means"
                ))
            }
            (None, Some(_)) => return Err("[labels] without label_field".into()),
            (None, None) => None,
        };
        Ok(Self {
            label_field,
            classes,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::fusion::PointLabel;
    use crate::survey::ClassUse;

    #[test]
    fn shipped_config_parses() {
        let c = BagConfig::from_toml(DEFAULT_BAG_TOML, &SurfaceCatalogue::builtin()).unwrap();
        assert_eq!(c.label_field.as_deref(), Some("label"));
        let t = c.classes.unwrap();
        assert_eq!(t.use_of(3), ClassUse::Label(PointLabel::Obstruction));
        assert_eq!(t.use_of(255), ClassUse::Drop);
        assert_eq!(t.use_of(9), ClassUse::Label(PointLabel::Unlabelled));
    }

    #[test]
    fn bad_configs_say_why() {
        let cat = SurfaceCatalogue::builtin();
        assert!(BagConfig::from_toml("label_field = \"l\"", &cat)
            .unwrap_err()
            .contains("[labels]"));
        assert!(BagConfig::from_toml("lable_field = \"l\"", &cat)
            .unwrap_err()
            .contains("lable_field"));
        assert_eq!(
            BagConfig::from_toml("", &cat).unwrap(),
            BagConfig::default()
        );
    }
}
