//! The JSON location (`components.mass.params.m`) of a line and column of a JSON text, for
//! errors the JSON parser reports by position only (a number out of range, a syntax error).
//! The text is scanned once up to that position, keeping the chain of open objects (with the
//! key being read) and arrays (with the index of the element being read).

enum Frame {
    /// An object: the last key read, and whether a key is expected next.
    Object { key: Option<String>, want_key: bool },
    /// An array: the index of the element being read.
    Array { index: usize },
}

/// The path, in the netlist's notation (keys joined by `.`, array elements as `[i]` from 0),
/// of the value at 1-based `line` and `column` of `json`; empty at the top level.
pub fn json_path_at(json: &str, line: usize, column: usize) -> String {
    let mut stack: Vec<Frame> = Vec::new();
    let (mut l, mut c) = (1, 0);
    let mut chars = json.chars();
    while let Some(ch) = chars.next() {
        if ch == '\n' {
            l += 1;
            c = 0;
        } else {
            c += 1;
        }
        if l > line || (l == line && c >= column) {
            break;
        }
        match ch {
            '"' => {
                let mut text = String::new();
                let mut escaped = false;
                for s in chars.by_ref() {
                    c += 1;
                    if s == '\n' {
                        l += 1;
                        c = 0;
                    }
                    match (escaped, s) {
                        (false, '\\') => escaped = true,
                        (false, '"') => break,
                        _ => {
                            escaped = false;
                            text.push(s);
                        }
                    }
                }
                if let Some(Frame::Object { key, want_key }) = stack.last_mut() {
                    if *want_key {
                        *key = Some(text);
                        *want_key = false;
                    }
                }
            }
            '{' => stack.push(Frame::Object {
                key: None,
                want_key: true,
            }),
            '[' => stack.push(Frame::Array { index: 0 }),
            '}' | ']' => {
                stack.pop();
            }
            ',' => match stack.last_mut() {
                Some(Frame::Object { want_key, .. }) => *want_key = true,
                Some(Frame::Array { index }) => *index += 1,
                None => {}
            },
            _ => {}
        }
    }
    let mut path = String::new();
    for frame in &stack {
        match frame {
            Frame::Object {
                key: Some(k),
                want_key: false,
            } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Frame::Object { .. } => break,
            Frame::Array { index } => path.push_str(&format!("[{index}]")),
        }
    }
    path
}

#[cfg(test)]
mod tests {
    use super::json_path_at;

    /// Line and column (1-based) of the first occurrence of `needle`.
    fn position(text: &str, needle: &str) -> (usize, usize) {
        let at = text.find(needle).unwrap();
        let before = &text[..at];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().unwrap().chars().count() + 1;
        (line, column)
    }

    #[test]
    fn issue18_a_number_out_of_range_is_located_by_its_json_path() {
        let text = "{\"format\": \"kirchhoff/1\",\n \"components\": {\n  \"wall\": {\"type\": \"translational.Fixed\"},\n  \"mass\": {\"type\": \"translational.Mass\", \"params\": {\"m\": 1e400}}}}";
        let (l, c) = position(text, "1e400");
        assert_eq!(json_path_at(text, l, c + 5), "components.mass.params.m");
        let arrays = r#"{"connections": [["a.b", "c.d"], ["e.f", 1e999]]}"#;
        let (l, c) = position(arrays, "1e999");
        assert_eq!(json_path_at(arrays, l, c), "connections[1][1]");
        // keys with escaped quotes and commas inside strings do not confuse the scan
        let tricky = r#"{"a\"b,": {"x,y": [1, 2, 3e999]}}"#;
        let (l, c) = position(tricky, "3e999");
        assert_eq!(json_path_at(tricky, l, c), "a\"b,.x,y[2]");
        assert_eq!(json_path_at("{}", 1, 1), "");
    }
}
