//! The dock's pose (position and yaw) from the lidar, for the docking task.
//!
//! The dock's design is public: four fingers, a back wall and three boards at the back of the
//! bays ([`DockModel`], `data/lidar/dock.toml`). A scan goes through Algorithm 1's cull and
//! into the world ([`DockNode`]); the points near the briefing's docking area are thinned
//! (`thin.rs`), and [`DockFitter`] fits the model's outline (`outline.rs`, looked up by cell in
//! `cells.rs`) to them by robust point-to-segment ICP (`solve.rs`): from the previous fit when
//! it has one, else from many starts (`start.rs`), keeping a fit only when it passes the checks
//! and, when acquired afresh, no distinct pose scores nearly as well (`score.rs`, `fit.rs`).

mod cells;
pub mod config;
mod fit;
mod model;
mod node;
mod outline;
mod score;
mod solve;
mod start;
mod thin;

pub use config::{DOCK_TOML, DockConfig};
pub use fit::{DockFit, DockFitter, FitCheck};
pub use model::DockModel;
pub use node::DockNode;
pub use outline::Segment;
