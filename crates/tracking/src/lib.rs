//! Between perception and the helm (the paper's 2.3 and 5.1.1): lidar features become tracks
//! with stable ids and colour decisions ([`track`]), and tracks become buffered polygons that
//! keep passages open ([`obstacle`]).
//!
//! Pure computation that knows nothing of the bus.

pub mod obstacle;
pub mod track;

pub use obstacle::{ObstacleManager, ObstacleParams};
pub use track::{Track, Tracker, TrackerParams};
