//! The level workshop's state: the editor of the level on screen and its live A* check,
//! the name it is saved under, and the race flown on it. Each accepted edit is installed
//! in the sandbox at once, so the world view, the readings and flight always show the
//! level as edited. No egui here: the Level tab (`ui/level_tab.rs`) and the world view's
//! edit mode (`ui/edit_view.rs`) draw it.

use std::path::{Path, PathBuf};

use crate::error::{AppError, Result};

use super::bundled::bundled_policy_dir;
use super::editor::Editor;
use super::feasibility_watch::FeasibilityWatch;
use super::playback::Playback;
use super::race::{Entrant, Race};
use super::sandbox::Sandbox;
use quadseek_sim::FileError;
use quadseek_sim::level::{Feasibility, Verdict};

/// Where a level saved under a bare name goes.
pub const LEVELS_DIR: &str = "assets/levels";

pub struct Workshop {
    /// The world view's pointer edits the level (`Tab`).
    pub editing: bool,
    pub editor: Editor,
    pub watch: FeasibilityWatch,
    /// The editor revision the sandbox flies.
    installed: u64,
    /// The name to save the level under, or a path.
    pub name: String,
    /// Saving may replace an existing file.
    pub replace: bool,
    pub entrants: [Entrant; 2],
    pub race: Option<Race>,
    /// Draw the race's pilots side by side, each in a view of its own, rather than over
    /// one world.
    pub split: bool,
    /// Play, pause and speed of the race.
    pub race_playback: Playback,
}

impl Workshop {
    /// A workshop editing the sandbox's level.
    pub fn new(sandbox: &Sandbox) -> Workshop {
        Workshop {
            editing: false,
            editor: Editor::new(
                sandbox.env().level().clone(),
                sandbox.env().config().object_size(),
            ),
            watch: FeasibilityWatch::default(),
            installed: 0,
            name: String::new(),
            replace: false,
            // The bundled policy against the oracle, until told otherwise.
            entrants: [
                Entrant::Policy(
                    bundled_policy_dir()
                        .map(|d| d.display().to_string())
                        .unwrap_or_default(),
                ),
                Entrant::Oracle,
            ],
            race: None,
            split: false,
            race_playback: Playback::default(),
        }
    }

    /// Starts or stops editing. Editing starts on the level on screen: the editor's own
    /// history is kept while the sandbox still flies the level it left, and a race ends.
    pub fn set_editing(&mut self, on: bool, sandbox: &Sandbox) {
        if on && !self.editing {
            let level = sandbox.env().level();
            if self.editor.level() != level {
                let (snap, grid) = (self.editor.snap, self.editor.grid);
                self.editor = Editor::new(level.clone(), sandbox.env().config().object_size());
                (self.editor.snap, self.editor.grid) = (snap, grid);
                self.installed = self.editor.revision();
            }
            self.race = None;
        }
        self.editing = on;
    }

    /// Installs the editor's newest level in the sandbox and asks for its A* check; call
    /// once a frame while editing.
    pub fn sync(&mut self, sandbox: &mut Sandbox) -> Result<()> {
        let object_size = sandbox.env().config().object_size();
        self.editor.set_object_size(object_size);
        let revision = self.editor.revision();
        self.watch.ask(
            self.editor.level(),
            Feasibility::for_object_size(object_size),
        );
        if revision != self.installed {
            self.installed = revision;
            sandbox.load_level(self.editor.level().clone())?;
        }
        Ok(())
    }

    /// The newest A* verdict and whether it is for the level as it is now.
    pub fn verdict(&mut self) -> Option<(&Verdict, bool)> {
        self.watch.verdict()
    }

    /// Where [`Workshop::save`] writes: a bare name goes to [`LEVELS_DIR`] as
    /// `NAME.json`; anything with a `/` or ending in `.json` is a path.
    pub fn save_path(&self) -> Result<PathBuf> {
        let name = self.name.trim();
        if name.is_empty() {
            return Err(AppError::Usage(
                "give the level a name (or a path ending in .json) to save it".into(),
            ));
        }
        if name.contains('/') || name.ends_with(".json") {
            let path = PathBuf::from(name);
            return Ok(if path.extension().is_none() {
                path.with_extension("json")
            } else {
                path
            });
        }
        if name.contains(['\\', ':']) || name.starts_with('.') {
            return Err(AppError::Usage(format!(
                "`{name}` is not a file name: use letters, digits, `-` and `_`"
            )));
        }
        Ok(Path::new(LEVELS_DIR).join(format!("{name}.json")))
    }

    /// Writes the sandbox's level (atomically) under [`Workshop::save_path`]; an existing
    /// file is replaced only when asked to.
    pub fn save(&self, sandbox: &Sandbox) -> Result<PathBuf> {
        let path = self.save_path()?;
        if path.exists() && !self.replace {
            return Err(AppError::Usage(format!(
                "{} exists: pick another name or tick \"replace\"",
                path.display()
            )));
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(FileError::of("create", dir))?;
        }
        sandbox.save_level(&path)?;
        Ok(path)
    }

    /// The name a level is sent to a curriculum under: the save name, else `edited level`.
    pub fn send_name(&self) -> String {
        let name = self.name.trim();
        let stem = Path::new(name)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned());
        stem.filter(|s| !s.is_empty())
            .unwrap_or_else(|| "edited level".to_owned())
    }

    /// Lines the entrants up on the sandbox's level.
    pub fn start_race(&mut self, sandbox: &Sandbox) -> Result<()> {
        let race = Race::new(
            sandbox.env().level(),
            &self.entrants,
            sandbox.env().config(),
            sandbox.seed,
        )?;
        self.editing = false;
        self.race = Some(race);
        self.race_playback.playing = true;
        Ok(())
    }

    /// One frame of the race, `dt` seconds after the last.
    pub fn fly_race(&mut self, dt: f32) -> Result<()> {
        let Some(race) = &mut self.race else {
            return Ok(());
        };
        let steps = match self.race_playback.due(dt) {
            None => 0,
            Some(super::playback::Due::Steps(n)) => n,
            // "max": a frame's worth of steps at a brisk pace.
            Some(super::playback::Due::For(_)) => 64,
        };
        for _ in 0..steps {
            if race.finished() {
                self.race_playback.playing = false;
                break;
            }
            race.step()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::SimConfig;
    use quadseek_sim::level::open_test_level;

    fn sandbox() -> Sandbox {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        sandbox.load_level(open_test_level()).unwrap();
        sandbox
    }

    #[test]
    fn edits_reach_the_sandbox_and_editing_starts_on_the_level_on_screen() {
        let mut sandbox = sandbox();
        let mut w = Workshop::new(&sandbox);
        w.set_editing(true, &sandbox);
        assert!(w.editor.add_obstacle(glam::Vec2::new(120.0, 40.0)));
        w.sync(&mut sandbox).unwrap();
        assert_eq!(sandbox.env().level().obstacles().len(), 1);
        w.set_editing(false, &sandbox);
        // A level drawn elsewhere is what the next edit starts from.
        sandbox.regenerate().unwrap();
        w.set_editing(true, &sandbox);
        assert_eq!(w.editor.level(), sandbox.env().level());
        assert!(!w.editor.can_undo());
    }

    #[test]
    fn save_names_become_files_under_assets_levels_or_paths() {
        let sandbox = sandbox();
        let mut w = Workshop::new(&sandbox);
        assert!(w.save_path().unwrap_err().to_string().contains("name"));
        w.name = "dead_end".into();
        assert_eq!(
            w.save_path().unwrap(),
            Path::new("assets/levels/dead_end.json")
        );
        w.name = "/tmp/x/corridor".into();
        assert_eq!(w.save_path().unwrap(), Path::new("/tmp/x/corridor.json"));
        assert_eq!(w.send_name(), "corridor");
        w.name = "..".into();
        assert!(w.save_path().is_err());
        let dir = std::env::temp_dir().join(format!("quadseek-workshop-{}", std::process::id()));
        w.name = dir.join("a.json").display().to_string();
        let path = w.save(&sandbox).unwrap();
        assert_eq!(
            quadseek_sim::Level::load(&path, 32.0).unwrap(),
            open_test_level()
        );
        let again = w.save(&sandbox).unwrap_err().to_string();
        assert!(
            again.contains("exists") && again.contains("replace"),
            "{again}"
        );
        w.replace = true;
        w.save(&sandbox).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
