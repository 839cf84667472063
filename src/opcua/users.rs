//! The user file of a secured server (`--opcua-users FILE`): one user a line,
//! `name:password` (the password is everything after the first `:`); blank lines and lines
//! starting with `#` are skipped. Names are unique and have no blanks; passwords are not
//! empty. Keep the file readable by its owner only: the passwords are in plain text.

use super::error::OpcUaError;
use std::path::Path;

/// One user of the server.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct User {
    /// User name.
    pub name: String,
    /// Password.
    pub password: String,
}

/// Read the users of `path`.
pub fn read_users(path: &Path) -> Result<Vec<User>, OpcUaError> {
    let text = std::fs::read_to_string(path).map_err(|source| OpcUaError::ReadingUsers {
        path: path.to_path_buf(),
        source,
    })?;
    parse_users(&text, path)
}

/// The users of a user file's `text` (`path` names it in errors).
pub fn parse_users(text: &str, path: &Path) -> Result<Vec<User>, OpcUaError> {
    let mut users: Vec<User> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let bad = |why: String| OpcUaError::Users {
            path: path.to_path_buf(),
            line: k + 1,
            why,
        };
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let (name, password) = line
            .split_once(':')
            .ok_or_else(|| bad("expected name:password".to_string()))?;
        if name.is_empty() || name.chars().any(char::is_whitespace) {
            return Err(bad(format!("user name {name:?} is empty or has blanks")));
        }
        if password.is_empty() {
            return Err(bad(format!("user {name} has an empty password")));
        }
        if users.iter().any(|u| u.name == name) {
            return Err(bad(format!("user {name} is listed twice")));
        }
        users.push(User {
            name: name.to_string(),
            password: password.to_string(),
        });
    }
    if users.is_empty() {
        return Err(OpcUaError::Users {
            path: path.to_path_buf(),
            line: 0,
            why: "no users".to_string(),
        });
    }
    Ok(users)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn users_parse_and_bad_lines_are_named() {
        let p = Path::new("users.txt");
        let u = parse_users("# operators\nalice:s3cr:et\n\nbob:pw\n", p).expect("users");
        assert_eq!(u.len(), 2);
        assert_eq!(u[0].password, "s3cr:et");
        let e = parse_users("alice:pw\nbob\n", p).expect_err("no colon");
        assert_eq!(e.to_string(), "users.txt:2: expected name:password");
        assert!(parse_users("alice:\n", p).is_err());
        assert!(parse_users("a b:pw\n", p).is_err());
        assert!(parse_users("a:x\na:y\n", p).is_err());
        assert!(parse_users("# none\n", p).is_err());
    }
}
