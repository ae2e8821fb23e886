//! What a mission asks of the tool wagon: the tools its `ChangeTool` states mount, the marker
//! that locates the wagon and any wagon position they give. A map run without a world file gets
//! a default wagon that serves exactly this (see [`roomtour_adapters::sim::World::add_default_wagon`]).

use roomtour_behaviors::states::ChangeToolParams;

use crate::mission::format::{MissionFile, StateKind, StateSpec};
use crate::mission::yaml::NodeDeserializer;

/// The behaviour type whose parameters name tools and the wagon.
const CHANGE_TOOL: &str = "ChangeTool";

/// The tool wagon a mission needs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WagonNeeds {
    /// Tool names, in the order the mission first asks for them, without repeats.
    pub tools: Vec<String>,
    /// The first marker label a `ChangeTool` locates the wagon by.
    pub marker: Option<String>,
    /// The first wagon position a `ChangeTool` gives, map frame.
    pub position: Option<[f64; 2]>,
}

impl WagonNeeds {
    /// What the `ChangeTool` states of `file` (includes already loaded) ask for. States whose
    /// parameters do not read are skipped: the mission check reports them.
    pub fn of(file: &MissionFile) -> Self {
        let mut needs = Self::default();
        for (_, state) in file.states.iter() {
            needs.visit(state);
        }
        needs
    }

    /// Whether any state changes tools.
    pub fn any(&self) -> bool {
        !self.tools.is_empty()
    }

    fn visit(&mut self, state: &StateSpec) {
        match state.kind() {
            Some(StateKind::Behavior(name, params)) if name.value == CHANGE_TOOL => {
                let Some(params) = params else { return };
                let Ok(p) = NodeDeserializer::read::<ChangeToolParams>(&params.value.0) else {
                    return;
                };
                if !self.tools.contains(&p.tool) {
                    self.tools.push(p.tool);
                }
                self.marker = self.marker.take().or(p.wagon_marker);
                self.position = self.position.or(p.wagon);
            }
            Some(StateKind::Behavior(..)) | None => {}
            Some(StateKind::Machine(m)) => {
                for (_, s) in m.states.iter() {
                    self.visit(s);
                }
            }
            Some(StateKind::Concurrence(c)) => {
                for (_, s) in c.children.iter() {
                    self.visit(s);
                }
            }
            Some(StateKind::ForEach(f)) => self.visit(&f.body),
            Some(StateKind::Retry(r)) => self.visit(&r.body),
            Some(StateKind::Timeout(t)) => self.visit(&t.body),
            Some(StateKind::Sequence(children) | StateKind::Fallback(children)) => {
                for s in children {
                    self.visit(s);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use std::path::Path;

    fn needs_of(path: &str) -> WagonNeeds {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let file = crate::mission::parse::load_file(&root.join(path)).unwrap();
        WagonNeeds::of(&file)
    }

    #[test]
    fn the_cleaning_mission_needs_the_vacuum_and_the_wagon_marker() {
        let needs = needs_of("clean-building.yaml");
        assert_eq!(needs.tools, vec!["vacuum".to_string()]);
        assert_eq!(needs.marker.as_deref(), Some("marker/wagon"));
        assert_eq!(needs.position, None);
        assert!(needs.any());
    }

    #[test]
    fn a_mission_without_tool_changes_needs_no_wagon() {
        let needs = needs_of("inspect-rooms.yaml");
        assert!(!needs.any());
        assert_eq!(needs, WagonNeeds::default());
    }
}
