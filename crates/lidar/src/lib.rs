//! Lidar perception: the paper's Algorithm 1 (cull by range, azimuth and intensity, voxel-grid
//! downsampling, Euclidean clustering, the persistent cluster list, world transform, boundary
//! rejection). Built in issue 5; this crate holds no code until then.
