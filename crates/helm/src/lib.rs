//! The helm: interval-programming objective grids over (course, speed) solved by exact argmax
//! (paper eq. 12), behaviors, observation mode, PID and differential thrust. Built in issue 9;
//! this crate holds no code until then.
