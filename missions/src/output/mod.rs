//! What a run leaves behind: the [`journal`] (`--journal DIR`, appended by the [`journaled`]
//! state wrapper as the mission goes), the [`report`] (`--report OUT.json`) and the
//! [`picture`] (`--picture OUT.png`); [`fleet_report`] is the report's section for several
//! robots.

pub mod fleet_picture;
pub mod fleet_report;
pub mod journal;
pub mod journaled;
pub mod picture;
pub mod report;
