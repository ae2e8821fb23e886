//! What one `RunMission` goal of `roomtour serve` asks for, checked: the mission (a file of
//! the missions folder or YAML text), the map, the parameters and the journal folder the goal
//! runs in. Every problem is a [`GoalProblem`] naming the goal's field, and the goal is
//! rejected before the robot moves.

use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use roomtour_robot::CameraModel;

use crate::mission::yaml::{self, NodeKind};
use crate::output::journal;

/// The file a goal's YAML text is written to inside its journal folder (so that `include:`s
/// and diagnostics have a file to name).
const TEXT_MISSION_FILE: &str = "goal-mission.yaml";
/// The marker a goal leaves in its journal folder when its run ended (not killed): such a run
/// is not interrupted, so there is nothing to resume.
const FINISHED_MARKER: &str = "finished";
/// Longest `parameters` text accepted, bytes (a few settings; more is a mistake).
const MAX_PARAMETERS_BYTES: usize = 64 * 1024;
/// How many hex digits of the mission's checksum name its journal folder.
const KEY_DIGITS: usize = 16;

/// A goal field that is not what `serve` expects: the goal is rejected with this message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("goal field `{field}`: {message}")]
pub struct GoalProblem {
    /// The goal field (`mission`, `map`, `parameters.seed`, …).
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

fn problem(field: &str, message: impl Into<String>) -> GoalProblem {
    GoalProblem {
        field: field.to_string(),
        message: message.into(),
    }
}

/// Where a goal's mission comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionSource {
    /// A file of the missions folder (the resolved path).
    File(PathBuf),
    /// YAML text sent in the goal.
    Text(String),
}

impl MissionSource {
    /// The goal's `mission`: YAML text when it spans lines, else a file name in `missions_dir`
    /// (relative, inside the folder: `..` and absolute paths are refused; it must exist).
    pub fn of(mission: &str, missions_dir: &Path) -> Result<Self, GoalProblem> {
        let m = mission.trim();
        if m.is_empty() {
            return Err(problem(
                "mission",
                "empty; expected a mission file name in the missions folder or the mission's YAML text",
            ));
        }
        if m.contains('\n') {
            if m.len() as u64 > yaml::MAX_FILE_BYTES {
                return Err(problem(
                    "mission",
                    format!(
                        "{} bytes of YAML; a mission may be at most {} bytes",
                        m.len(),
                        yaml::MAX_FILE_BYTES
                    ),
                ));
            }
            return Ok(Self::Text(mission.to_string()));
        }
        let name = Path::new(m);
        if !name
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
        {
            return Err(problem(
                "mission",
                format!(
                    "{m:?} leaves the missions folder; expected a file name inside {}",
                    missions_dir.display()
                ),
            ));
        }
        let path = missions_dir.join(name);
        if !path.is_file() {
            return Err(problem(
                "mission",
                format!("no mission file {m:?} in {}", missions_dir.display()),
            ));
        }
        // One spelling per file, so its journal folder does not depend on how --missions was
        // given.
        Ok(Self::File(path.canonicalize().unwrap_or(path)))
    }

    /// The journal folder of this mission under `journal_dir`: one per mission (its file name
    /// or its text), so that a goal with `resume` finds the run a killed `serve` left.
    pub fn journal_dir(&self, journal_dir: &Path) -> PathBuf {
        let (kind, bytes) = match self {
            Self::File(path) => ("file", path.to_string_lossy().into_owned().into_bytes()),
            Self::Text(text) => ("text", text.clone().into_bytes()),
        };
        let sum = journal::checksum(bytes);
        let key: String = sum.chars().take(KEY_DIGITS).collect();
        journal_dir.join(format!("{kind}-{key}"))
    }

    /// The mission file to load: the file itself, or the text written into `dir` (the goal's
    /// journal folder, created if needed).
    pub fn file_in(&self, dir: &Path) -> Result<PathBuf, String> {
        match self {
            Self::File(path) => Ok(path.clone()),
            Self::Text(text) => {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
                let path = dir.join(TEXT_MISSION_FILE);
                std::fs::write(&path, text)
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
                Ok(path)
            }
        }
    }
}

/// The goal's `parameters`: settings of the run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Parameters {
    /// Seed of the behaviours' random choices (`seed`).
    pub seed: Option<u64>,
    /// The robot's camera (`camera`: `FIELD=VALUE,...` as `--camera`, or a mapping of fields).
    pub camera: Option<CameraModel>,
    /// Visit only these rooms (`rooms`: a list of room ids), as `roomtour run --rooms`.
    pub rooms: Option<Vec<u32>>,
    /// The rooms checksum the robot's map must have (`map_checksum`), as `roomtour run
    /// --map-checksum`.
    pub map_checksum: Option<String>,
}

/// The keys `parameters` may hold.
const PARAMETER_KEYS: [&str; 4] = ["seed", "camera", "rooms", "map_checksum"];

impl Parameters {
    /// Parses `text`, a YAML (or JSON) mapping; empty is no parameters.
    pub fn parse(text: &str) -> Result<Self, GoalProblem> {
        if text.trim().is_empty() {
            return Ok(Self::default());
        }
        if text.len() > MAX_PARAMETERS_BYTES {
            return Err(problem(
                "parameters",
                format!("{} bytes; at most {MAX_PARAMETERS_BYTES} bytes", text.len()),
            ));
        }
        let file: Arc<str> = Arc::from("parameters");
        let node = yaml::parse(text, &file).map_err(|d| problem("parameters", d.to_string()))?;
        let Some(entries) = node.as_map() else {
            return Err(problem(
                "parameters",
                format!(
                    "{}; expected a mapping such as {{seed: 7}}",
                    node.kind.describe()
                ),
            ));
        };
        let mut p = Self::default();
        for (key, value) in entries {
            let k = key.key_text();
            let field = format!("parameters.{k}");
            match k.as_str() {
                "seed" => match value.kind {
                    NodeKind::Int(n) if n >= 0 => p.seed = u64::try_from(n).ok(),
                    _ => {
                        return Err(problem(
                            &field,
                            format!("{}; expected an integer >= 0", value.kind.describe()),
                        ));
                    }
                },
                "camera" => {
                    let spec = camera_spec(value).ok_or_else(|| {
                        problem(
                            &field,
                            format!(
                                "{}; expected FIELD=VALUE pairs (e.g. \"range_m=4,fov_deg=70\") or a mapping of fields to numbers",
                                value.kind.describe()
                            ),
                        )
                    })?;
                    let camera = CameraModel::parse(&spec)
                        .map_err(|e| problem(&format!("{field}.{}", e.field), e.message))?;
                    p.camera = Some(camera);
                }
                "rooms" => {
                    let ids = value.as_seq().and_then(|items| {
                        items
                            .iter()
                            .map(|i| match i.kind {
                                NodeKind::Int(n) => u32::try_from(n).ok(),
                                _ => None,
                            })
                            .collect::<Option<Vec<u32>>>()
                    });
                    match ids {
                        Some(ids) => p.rooms = Some(ids),
                        None => {
                            return Err(problem(
                                &field,
                                format!(
                                    "{}; expected a list of room ids such as [3, 7, 9]",
                                    value.kind.describe()
                                ),
                            ));
                        }
                    }
                }
                "map_checksum" => match value.as_str() {
                    Some(sum) if !sum.trim().is_empty() => {
                        p.map_checksum = Some(sum.trim().to_string());
                    }
                    _ => {
                        return Err(problem(
                            &field,
                            format!(
                                "{}; expected the rooms checksum as a string of hex digits",
                                value.kind.describe()
                            ),
                        ));
                    }
                },
                _ => {
                    return Err(problem(
                        &field,
                        format!("unknown; expected one of {}", PARAMETER_KEYS.join(", ")),
                    ));
                }
            }
        }
        Ok(p)
    }
}

/// A camera spec `FIELD=VALUE,...` from a string or a mapping of fields to numbers.
fn camera_spec(value: &yaml::Node) -> Option<String> {
    if let Some(s) = value.as_str() {
        return Some(s.to_string());
    }
    let pairs: Option<Vec<String>> = value
        .as_map()?
        .iter()
        .map(|(k, v)| {
            let n = match v.kind {
                NodeKind::Int(i) => i as f64,
                NodeKind::Float(f) => f,
                _ => return None,
            };
            Some(format!("{}={n}", k.key_text()))
        })
        .collect();
    pairs.map(|p| p.join(","))
}

/// The goal's `map`: a map_server YAML path, or `None` (empty) for the robot's map.
pub fn map_path(map: &str) -> Result<Option<PathBuf>, GoalProblem> {
    let m = map.trim();
    if m.is_empty() {
        return Ok(None);
    }
    let path = PathBuf::from(m);
    if !path.is_file() {
        return Err(problem(
            "map",
            format!(
                "{m:?} is not a file; expected a map_server YAML (or empty for the robot's map)"
            ),
        ));
    }
    Ok(Some(path))
}

/// Whether a goal may resume from the journal in `dir`: there is one, and its run did not end.
pub fn check_resumable(dir: &Path) -> Result<(), GoalProblem> {
    if !journal::Journal::path_in(dir).is_file() {
        return Err(problem(
            "resume",
            "nothing to resume: this mission has no journal (it never ran here, or under another --journal-dir)",
        ));
    }
    if let Ok(outcome) = std::fs::read_to_string(dir.join(FINISHED_MARKER)) {
        return Err(problem(
            "resume",
            format!(
                "nothing to resume: the last run of this mission ended (outcome {})",
                outcome.trim()
            ),
        ));
    }
    Ok(())
}

/// Marks the run in `dir` as ended with `outcome` (a later `resume` refuses it), or as
/// started (`None`: the marker goes).
pub fn mark_finished(dir: &Path, outcome: Option<&str>) -> std::io::Result<()> {
    let marker = dir.join(FINISHED_MARKER);
    match outcome {
        Some(o) => std::fs::write(marker, format!("{o}\n")),
        None => match std::fs::remove_file(marker) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
            _ => Ok(()),
        },
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn missions() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn a_mission_is_a_file_of_the_folder_or_yaml_text() {
        let m = MissionSource::of("inspect-rooms.yaml", &missions()).unwrap();
        assert_eq!(
            m,
            MissionSource::File(missions().join("inspect-rooms.yaml"))
        );
        let text = "name: X\nroot: {}\n";
        assert_eq!(
            MissionSource::of(text, &missions()).unwrap(),
            MissionSource::Text(text.into())
        );
        for (bad, needle) in [
            ("../Cargo.toml", "leaves the missions folder"),
            ("/etc/passwd", "leaves the missions folder"),
            ("nope.yaml", "no mission file"),
            ("  ", "empty"),
        ] {
            let e = MissionSource::of(bad, &missions()).unwrap_err();
            assert_eq!(e.field, "mission");
            assert!(e.message.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn each_mission_has_its_own_journal_folder() {
        let j = Path::new("/j");
        let a = MissionSource::Text("a\nb".into()).journal_dir(j);
        let b = MissionSource::Text("a\nc".into()).journal_dir(j);
        let f = MissionSource::File("/m/x.yaml".into()).journal_dir(j);
        assert_ne!(a, b);
        assert_eq!(a, MissionSource::Text("a\nb".into()).journal_dir(j));
        assert!(a.starts_with(j) && f.starts_with(j));
        assert!(
            f.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("file-")
        );
    }

    #[test]
    fn parameters_are_a_mapping_of_known_settings() {
        assert_eq!(Parameters::parse("").unwrap(), Parameters::default());
        let p = Parameters::parse("{\"seed\": 7, \"camera\": {\"range_m\": 4}}").unwrap();
        assert_eq!(p.seed, Some(7));
        assert_eq!(p.camera.unwrap().range_m, 4.0);
        let p = Parameters::parse("camera: range_m=3,fov_deg=60\n").unwrap();
        assert_eq!(p.camera.unwrap().fov_deg, 60.0);
        let p = Parameters::parse("{rooms: [3, 7], map_checksum: \"00ab\"}").unwrap();
        assert_eq!(p.rooms, Some(vec![3, 7]));
        assert_eq!(p.map_checksum.as_deref(), Some("00ab"));
        for (bad, field) in [
            ("speed: 3", "parameters.speed"),
            ("seed: -1", "parameters.seed"),
            ("seed: [1]", "parameters.seed"),
            ("camera: {range_m: -4}", "parameters.camera.range_m"),
            ("rooms: 3", "parameters.rooms"),
            ("rooms: [1, -2]", "parameters.rooms"),
            ("map_checksum: 12", "parameters.map_checksum"),
            ("[1, 2]", "parameters"),
            ("{seed: ", "parameters"),
        ] {
            let e = Parameters::parse(bad).unwrap_err();
            assert_eq!(e.field, field, "{bad}: {e}");
        }
    }

    #[test]
    fn only_an_interrupted_run_can_be_resumed() {
        let dir = std::env::temp_dir().join(format!("roomtour-serve-goal-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let e = check_resumable(&dir).unwrap_err();
        assert!(e.message.contains("no journal"), "{e}");
        std::fs::write(journal::Journal::path_in(&dir), "{}\n").unwrap();
        check_resumable(&dir).unwrap();
        mark_finished(&dir, Some("succeeded")).unwrap();
        let e = check_resumable(&dir).unwrap_err();
        assert!(e.message.contains("outcome succeeded"), "{e}");
        mark_finished(&dir, None).unwrap();
        mark_finished(&dir, None).unwrap();
        check_resumable(&dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_map_is_named() {
        assert_eq!(map_path(" ").unwrap(), None);
        assert_eq!(map_path("/no/such.yaml").unwrap_err().field, "map");
    }
}
