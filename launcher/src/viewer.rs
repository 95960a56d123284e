//! The optional view stage (`vctp foxglove`, the `viewer` crate): what `--foxglove`
//! and `--record` of `vctp run` / `vctp demo` ask for. It is started like the other
//! stages, as its own process, and only observes: the pipeline never waits for it.

use std::net::SocketAddr;
use std::path::PathBuf;
use terrain::Heading;

/// What the view serves and records.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerOptions {
    /// Foxglove WebSocket address (None: no live view).
    pub listen: Option<SocketAddr>,
    /// MCAP recording of the view (None: no recording).
    pub record: Option<PathBuf>,
    /// Heading bin whose K is shown.
    pub heading: Heading,
}

impl ViewerOptions {
    /// One line for the timeline: where to connect and what is recorded.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(a) = self.listen {
            parts.push(format!(
                "live view on ws://{a} (Foxglove: Open connection → Foxglove WebSocket)"
            ));
        }
        if let Some(p) = &self.record {
            parts.push(format!("recording {}", p.display()));
        }
        parts.push(format!("K of heading bin {}", self.heading.bin()));
        parts.join("; ")
    }
}
