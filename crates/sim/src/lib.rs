//! Simulator: a rapier2d WAM-V in a buoy and dock world, sensor models, courses and a judge that
//! scores each task. Built in issues 3 and 4; this crate holds no code until then.
