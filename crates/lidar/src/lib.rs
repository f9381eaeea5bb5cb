//! Lidar perception: the paper's Algorithm 1, steps 1-5 (section 2.1).
//!
//! A scan goes through [`cull`] (eq. 1, plus height above the water), [`voxel`] (a voxel-grid
//! centroid per occupied cell), [`cluster`] (Euclidean clustering on a uniform grid),
//! [`world`] (eq. 2: the pose at the scan's time, and the course boundary) and [`persist`] (the
//! persistent cluster list: lifetime K, features past `K_min`, stable ids). [`Detector`] runs
//! them in order on reused buffers; [`node::LidarNode`] wires it to the bus. Everything except
//! `node` is pure computation that knows nothing of the bus.
//!
//! [`dock`] fits the dock's known shape to the same culled points, for the docking task:
//! [`DockFitter`] (pure) and [`DockNode`] (`perception/dock`).

pub mod cluster;
pub mod config;
pub mod cull;
pub mod detector;
pub mod dock;
pub mod grid;
pub mod math;
pub mod node;
pub mod persist;
pub mod voxel;
pub mod world;

pub use config::{ConfigError, LidarConfig};
pub use detector::Detector;
pub use dock::{DockConfig, DockFit, DockFitter, DockModel, DockNode};
pub use node::LidarNode;
