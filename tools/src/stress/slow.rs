//! `--slow-consumer costd:MS|plannerd:MS`: one daemon sleeps MS ms after each
//! update it handles (its `--slow-ms` test flag), so that at a rate above 1000/MS
//! Hz its subscriber buffers overflow and the loss has to be repaired by the resync
//! path (a snapshot), not silently.

use serde::Serialize;
use std::str::FromStr;

/// Which daemon is slowed down.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SlowStage {
    /// costd: increments overflow its buffer; it resyncs from `vctp/map/snapshot`.
    Costd,
    /// plannerd: cost updates and increments overflow its buffers; it resyncs from
    /// `vctp/cost/snapshot` and `vctp/map/snapshot`.
    Plannerd,
}

impl SlowStage {
    /// The stage's name (and subcommand).
    pub fn name(self) -> &'static str {
        match self {
            SlowStage::Costd => "costd",
            SlowStage::Plannerd => "plannerd",
        }
    }
}

/// A slow daemon and its delay per update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SlowConsumer {
    /// The daemon.
    pub stage: SlowStage,
    /// Sleep after each update, ms.
    pub ms: u64,
}

/// The largest delay accepted, ms (the daemons' `--slow-ms` bound).
pub(super) const MAX_SLOW_MS: u64 = 60_000;

impl FromStr for SlowConsumer {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (stage, ms) = s
            .split_once(':')
            .ok_or_else(|| format!("`{s}`: expected costd:MS or plannerd:MS"))?;
        let stage = match stage.trim() {
            "costd" => SlowStage::Costd,
            "plannerd" => SlowStage::Plannerd,
            other => return Err(format!("`{other}`: the slow consumer is costd or plannerd")),
        };
        let ms = ipc_types::bounds::parse_u64_in(ms.trim(), 1, MAX_SLOW_MS, "ms")?;
        Ok(Self { stage, ms })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses() {
        assert_eq!(
            "plannerd:25".parse::<SlowConsumer>(),
            Ok(SlowConsumer {
                stage: SlowStage::Plannerd,
                ms: 25
            })
        );
        assert_eq!(
            "costd:1".parse::<SlowConsumer>().map(|s| s.stage),
            Ok(SlowStage::Costd)
        );
        for bad in [
            "costd",
            "mapper:5",
            "costd:0",
            "costd:-1",
            "costd:1e9",
            "plannerd:x",
        ] {
            assert!(bad.parse::<SlowConsumer>().is_err(), "{bad}");
        }
    }
}
