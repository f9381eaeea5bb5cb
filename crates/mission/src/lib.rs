//! Mission: the five RobotX task state machines and their reports. This crate holds no code until
//! the mission issue.
