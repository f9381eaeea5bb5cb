//! Ground station: the shoreside egui console (map, tracks, hulls, objective functions, camera,
//! task status, manual override and e-stop, log replay). This crate holds no code until its issue.
