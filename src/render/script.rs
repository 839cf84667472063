//! Window scripts (`--script FILE`): input fed to the viewer one step per frame.
//!
//! One step a line, `#` starts a comment:
//!
//! ```text
//! wait 10          # let 10 frames pass
//! orbit 120 -40    # drag to orbit by (dx, dy) px
//! pan 30 0         # drag to pan by (dx, dy) px
//! zoom 2           # wheel steps (+ in, - out)
//! click 640 360    # click a pixel
//! select 5         # click support 5's canopy
//! key C            # press a key: Space N + - F C A V H Q
//! pause | play | step | quit
//! ```

use std::path::Path;

use super::controls::{key_action, Action};
use super::error::RenderError;

/// One scripted step.
#[derive(Debug, Clone, PartialEq)]
pub enum ScriptStep {
    /// Let frames pass.
    Wait(u32),
    /// Apply an action (with the script text, for the log).
    Do(Action, String),
    /// Set the pause state (idempotent, unlike Space).
    SetPaused(bool, String),
}

/// Parses script text; `path` only names the source in errors.
pub fn parse_script(text: &str, path: &Path) -> Result<Vec<ScriptStep>, RenderError> {
    let mut steps = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let err = |message: String| RenderError::Script {
            path: path.to_path_buf(),
            line: n + 1,
            message,
        };
        let words: Vec<&str> = line.split_whitespace().collect();
        let nums = |count: usize| -> Result<Vec<f32>, RenderError> {
            if words.len() != count + 1 {
                return Err(err(format!("'{}' takes {count} number(s)", words[0])));
            }
            words[1..]
                .iter()
                .map(|w| w.parse::<f32>().map_err(|e| err(format!("'{w}': {e}"))))
                .collect()
        };
        let text = line.to_string();
        let step = match words[0] {
            "wait" => {
                let v = nums(1)?;
                if v[0] < 0.0 {
                    return Err(err("wait takes a frame count >= 0".to_string()));
                }
                ScriptStep::Wait(v[0] as u32)
            }
            "orbit" | "pan" | "click" => {
                let v = nums(2)?;
                let action = match words[0] {
                    "orbit" => Action::Orbit {
                        dx_px: v[0],
                        dy_px: v[1],
                    },
                    "pan" => Action::Pan {
                        dx_px: v[0],
                        dy_px: v[1],
                    },
                    _ => Action::Click {
                        x_px: v[0],
                        y_px: v[1],
                    },
                };
                ScriptStep::Do(action, text)
            }
            "zoom" => ScriptStep::Do(Action::Zoom { steps: nums(1)?[0] }, text),
            "select" => {
                let v = nums(1)?;
                if v[0] < 0.0 || v[0].fract() != 0.0 {
                    return Err(err("select takes a support index".to_string()));
                }
                ScriptStep::Do(Action::SelectSupport(v[0] as usize), text)
            }
            "key" => {
                let key = words
                    .get(1)
                    .ok_or_else(|| err("key needs a key".to_string()))?;
                let action =
                    key_action(key).ok_or_else(|| err(format!("no action on key '{key}'")))?;
                ScriptStep::Do(action, text)
            }
            "pause" => ScriptStep::SetPaused(true, text),
            "play" => ScriptStep::SetPaused(false, text),
            "step" => ScriptStep::Do(Action::Step, text),
            "quit" => ScriptStep::Do(Action::Quit, text),
            other => return Err(err(format!("unknown step '{other}'"))),
        };
        steps.push(step);
    }
    Ok(steps)
}

/// Reads and parses a script file.
pub fn read_script(path: &Path) -> Result<Vec<ScriptStep>, RenderError> {
    let text = std::fs::read_to_string(path).map_err(|source| RenderError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_script(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_step_and_names_the_bad_line() {
        let text = "wait 3\norbit 10 -5 # drag\n\npan 1 2\nzoom -1\nclick 5 6\nselect 2\nkey Space\npause\nplay\nstep\nquit\n";
        let steps = parse_script(text, Path::new("s.txt")).expect("parses");
        assert_eq!(steps.len(), 11);
        assert_eq!(steps[0], ScriptStep::Wait(3));
        assert!(matches!(steps[6], ScriptStep::Do(Action::TogglePause, _)));
        let e = parse_script("wait 1\nfly 2\n", Path::new("s.txt")).expect_err("bad step");
        assert_eq!(e.to_string(), "s.txt:2: unknown step 'fly'");
    }
}
