//! The RoboCommand MQTT topics.

/// The course, retained: judges -> every team.
pub const COURSE: &str = "robocommand/robotx/course";

/// A vehicle's reports: team -> judges.
pub fn report(team: &str, vehicle: &str) -> String {
    format!("robocommand/robotx/{team}/{vehicle}/report")
}

/// A team's requests (the run declaration): team -> judges.
pub fn request(team: &str) -> String {
    format!("robocommand/robotx/{team}/request")
}

/// A team's commands (run start, task commands): judges -> team.
pub fn command(team: &str) -> String {
    format!("robocommand/robotx/{team}/command")
}

/// Every team's reports (the judges' subscription).
pub const ALL_REPORTS: &str = "robocommand/robotx/+/+/report";
/// Every team's requests (the judges' subscription).
pub const ALL_REQUESTS: &str = "robocommand/robotx/+/request";

/// `(team, vehicle)` of a report topic.
pub fn parse_report(topic: &str) -> Option<(&str, &str)> {
    match topic.split('/').collect::<Vec<_>>().as_slice() {
        ["robocommand", "robotx", team, vehicle, "report"] => Some((team, vehicle)),
        _ => None,
    }
}

/// The team of a request topic.
pub fn parse_request(topic: &str) -> Option<&str> {
    match topic.split('/').collect::<Vec<_>>().as_slice() {
        ["robocommand", "robotx", team, "request"] => Some(team),
        _ => None,
    }
}

/// A topic level must be non-empty and free of MQTT's `/`, `+` and `#`.
pub fn valid_level(s: &str) -> bool {
    !s.is_empty() && !s.contains(['/', '+', '#'])
}
