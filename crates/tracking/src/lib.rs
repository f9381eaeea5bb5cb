//! Between perception and the helm (the paper's 2.3 and 5.1.1): lidar features become tracks
//! with stable ids and colour decisions ([`track`]), and tracks become buffered polygons that
//! keep passages open ([`obstacle`]); coloured pairs of buoys become gates ([`gate`]).
//!
//! All but [`node`] are pure computation that knows nothing of the bus.

pub mod gate;
pub mod node;
pub mod obstacle;
pub mod track;

pub use gate::{GateFinder, GateParams, GateRule};
pub use node::TrackingNode;
pub use obstacle::{ObstacleManager, ObstacleParams};
pub use track::{Track, Tracker, TrackerParams};
