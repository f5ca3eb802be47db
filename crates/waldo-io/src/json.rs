//! JSON text as the project's readers take it: the field being read where malformed text
//! broke, and the `format` field that every waldo JSON file (hand profile, scene, robot
//! description, robot program, view session, reports) starts with.

use serde_json::{Map, Value};

/// The dotted path (`thumb.gain.tr`, `ring.lengths[2]`, `pose.position[1]`) of the JSON
/// value being read at a (1-based) line and column of possibly malformed text, as
/// `serde_json` reports them: a forgiving scan that tracks object keys and array
/// indices up to that point. `None` at the top level.
pub fn json_path_at(text: &str, line: usize, column: usize) -> Option<String> {
    enum Level {
        Object(Option<String>),
        Array(usize),
    }
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            offset += l.char_indices().nth(column.saturating_sub(1)).map(|(b, _)| b).unwrap_or(l.len());
            break;
        }
        offset += l.len();
    }
    let mut stack: Vec<Level> = Vec::new();
    let mut chars = text[..offset.min(text.len())].chars().peekable();
    let mut expect_key = false;
    while let Some(c) = chars.next() {
        match c {
            '{' => {
                stack.push(Level::Object(None));
                expect_key = true;
            }
            '[' => stack.push(Level::Array(0)),
            '}' | ']' => {
                stack.pop();
            }
            ',' => match stack.last_mut() {
                Some(Level::Array(i)) => *i += 1,
                Some(Level::Object(_)) => expect_key = true,
                None => {}
            },
            ':' => expect_key = false,
            '"' => {
                let mut sbuf = String::new();
                while let Some(d) = chars.next() {
                    match d {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => sbuf.push(d),
                    }
                }
                if expect_key {
                    if let Some(Level::Object(k)) = stack.last_mut() {
                        *k = Some(sbuf);
                    }
                }
            }
            _ => {}
        }
    }
    let mut path = String::new();
    for level in &stack {
        match level {
            Level::Object(Some(k)) => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Level::Object(None) => {}
            Level::Array(i) => path.push_str(&format!("[{i}]")),
        }
    }
    (!path.is_empty()).then_some(path)
}

/// A `serde_json` error message without its " at line L column C" tail, preceded by the
/// field being read when the text broke (`field `pose.position[1]`: expected value`).
pub fn json_error_message(text: &str, e: &serde_json::Error) -> String {
    let msg = e.to_string().split(" at line ").next().unwrap_or_default().to_string();
    match json_path_at(text, e.line(), e.column()) {
        Some(field) => format!("field `{field}`: {msg}"),
        None => msg,
    }
}

/// The first characters of a text that cannot be JSON (its first non-blank character is
/// neither `{` nor `[`), for a message; `None` for a text that may be JSON.
pub fn not_json(text: &str) -> Option<String> {
    let t = text.trim_start();
    match t.chars().next() {
        None | Some('{') | Some('[') => None,
        Some(_) => Some(t.chars().take(24).take_while(|c| *c != '\n' && *c != '\r').collect()),
    }
}

/// Check the `format` field of a JSON object's top level against the one format this
/// reader takes; the error is the message for field `format` (missing, not a string, or
/// another format).
pub fn check_format(top: &Map<String, Value>, expected: &str) -> Result<(), String> {
    match top.get("format") {
        Some(Value::String(s)) => check_format_name(s, expected),
        Some(other) => Err(format!("must be the string `{expected}`, got {other}")),
        None => Err(format!("missing (expected `{expected}`)")),
    }
}

/// Check a `format` value already read as a string (a file parsed straight into a typed
/// struct): the message for field `format` when it is another format.
pub fn check_format_name(found: &str, expected: &str) -> Result<(), String> {
    if found == expected {
        Ok(())
    } else {
        Err(format!("unknown format `{found}` (expected `{expected}`)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_paths() {
        let t = "{\"pose\": {\"position\": [1, NaN, 2]}}";
        let e = serde_json::from_str::<serde_json::Value>(t).unwrap_err();
        assert_eq!(json_error_message(t, &e), "field `pose.position[1]`: expected value");
        assert_eq!(json_path_at("{", 1, 1), None);
    }

    #[test]
    fn a_text_that_is_not_json_is_said_to_be_so() {
        let text = "thumb_rotation,thumb_mpj\n0,1\n";
        let e = serde_json::from_str::<serde_json::Value>(text).unwrap_err();
        let msg = crate::FileError::json(std::path::Path::new("h.json"), text, &e).to_string();
        assert!(msg.contains("not a JSON document (it starts with `thumb_rotation,thumb_mpj`)"), "{msg}");
        assert_eq!(not_json("  {\"a\": 1"), None);
        assert_eq!(not_json(""), None);
    }

    #[test]
    fn the_format_field_is_named_in_every_way_it_can_be_wrong() {
        let top = |t: &str| serde_json::from_str::<Map<String, Value>>(t).unwrap();
        assert_eq!(check_format(&top(r#"{"format": "waldo-x/1"}"#), "waldo-x/1"), Ok(()));
        assert_eq!(
            check_format(&top(r#"{"format": "waldo-x/2"}"#), "waldo-x/1"),
            Err("unknown format `waldo-x/2` (expected `waldo-x/1`)".into())
        );
        assert_eq!(
            check_format(&top(r#"{"format": 1}"#), "waldo-x/1"),
            Err("must be the string `waldo-x/1`, got 1".into())
        );
        assert_eq!(check_format(&top("{}"), "waldo-x/1"), Err("missing (expected `waldo-x/1`)".into()));
    }
}
