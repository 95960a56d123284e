//! The publishing side of a map source: every increment is applied to the
//! published map and then sent on `vctp/map/increments`; snapshot requests on
//! `vctp/map/snapshot` (the server stays the caller's, so that its listener can be
//! attached to the caller's WaitSet) are answered from that map. Used by
//! [`super::play`] (the replayer, the mapper process) and by any other producer
//! (`vctp stress`).

use std::time::Instant;

use iceoryx2::prelude::*;
use ipc_types::transport::{settings, IncrementPublisher, MapSnapshotServer};
use ipc_types::{MapCell, MapIncrementHeader};
use tracing::{debug, info};

use super::error::SourceError;
use super::snapshot::map_snapshot_header;
use terrain::{GridGeometry, MapParams, TerrainMap};

/// Increment publisher + the map it has published.
#[derive(Debug)]
pub struct MapSource {
    publisher: IncrementPublisher,
    map: Option<TerrainMap>,
    map_seq: u64,
    stamp_ns: u64,
    served: u64,
    last_liveness: Instant,
}

impl MapSource {
    /// Creates the increments publisher on `node`, and the snapshot server to
    /// pass to [`MapSource::serve`].
    pub fn create(node: &Node<ipc::Service>) -> Result<(Self, MapSnapshotServer), SourceError> {
        let server = MapSnapshotServer::create(node, &settings::MAP_SNAPSHOT)?;
        let source = Self {
            publisher: IncrementPublisher::create(node, &settings::MAP_INCREMENTS)?,
            map: None,
            map_seq: 0,
            stamp_ns: 0,
            served: 0,
            last_liveness: Instant::now(),
        };
        Ok((source, server))
    }

    /// Subscribers connected to `vctp/map/increments`.
    pub fn subscriber_count(&self) -> usize {
        self.publisher.subscriber_count()
    }

    /// Snapshot requests answered so far.
    pub fn served(&self) -> u64 {
        self.served
    }

    /// Applies increment number `index` to the published map (created from the
    /// first increment), then publishes it. Returns its `seq`.
    pub fn publish(
        &mut self,
        index: usize,
        h: &MapIncrementHeader,
        cells: &[MapCell],
    ) -> Result<u64, SourceError> {
        let apply = |cause| SourceError::Apply { index, cause };
        let map = match self.map.as_mut() {
            Some(map) => map,
            None => {
                let geometry = GridGeometry::of_header(h);
                let map =
                    TerrainMap::new(geometry, h.map_id, MapParams::default()).map_err(apply)?;
                self.map.insert(map)
            }
        };
        map.apply(h, cells).map_err(apply)?;
        let seq = self.publisher.publish_slice(*h, cells)?;
        self.map_seq = seq;
        self.stamp_ns = h.stamp_ns;
        Ok(seq)
    }

    /// Answers pending snapshot requests; on the liveness interval, delivers
    /// history to late joiners and cleans up dead peers.
    pub fn serve(&mut self, server: &MapSnapshotServer) -> Result<(), SourceError> {
        server.drain_events()?;
        if server.has_requests()? {
            let header = map_snapshot_header(self.map.as_ref(), self.map_seq, self.stamp_ns);
            let answered = match (&self.map, self.map_seq) {
                (Some(map), seq) if seq > 0 => {
                    server.serve_with(&header, map.geometry().len(), |k| map.cell(k))?
                }
                _ => server.serve_with(&header, 0, |_| MapCell::UNOBSERVED)?,
            };
            self.served += answered as u64;
            debug!(answered, map_seq = self.map_seq, "map snapshot served");
        }
        if self.last_liveness.elapsed() >= settings::LIVENESS_INTERVAL {
            self.last_liveness = Instant::now();
            self.publisher.update_connections()?;
            let cleaned = self.publisher.service().try_cleanup_dead_nodes().cleanups
                + server.try_cleanup_dead_nodes();
            if cleaned > 0 {
                info!(cleaned, "cleaned up dead nodes");
            }
        }
        Ok(())
    }
}
