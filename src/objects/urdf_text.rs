//! Reading URDF text, its errors placed on a line. urdf-rs sorts the document and parses the
//! sorted copy, so its errors carry no position in the user's file. Here the text is first read
//! as XML (quick-xml) for syntax, naming the line of a malformed construct or of a start tag never
//! closed; an error urdf-rs then finds in well-formed XML is placed on the first line holding the
//! value it quotes (`... for [0.14 0.05 abc]`), when it quotes one.

use quick_xml::events::Event;

const NOT_URDF: &str = "not a readable URDF";

/// The robot `text` describes, or what is wrong with it in words, with its line when one can be
/// named (`line 25: not a readable URDF: not well-formed XML: ...`).
pub fn read_urdf(text: &str) -> Result<urdf_rs::Robot, String> {
    check_xml(text).map_err(|(line, reason)| {
        format!("line {line}: {NOT_URDF}: not well-formed XML: {reason}")
    })?;
    urdf_rs::read_from_string(text).map_err(|e| {
        let reason = e.to_string();
        match quoted_values(&reason)
            .iter()
            .find_map(|value| line_holding(text, value))
        {
            Some(line) => format!("line {line}: {NOT_URDF}: {reason}"),
            None => format!("{NOT_URDF}: {reason}"),
        }
    })
}

/// The line (from 1) of byte `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// `text` as XML: its first syntax error, or a start tag left open at the end, with the line.
fn check_xml(text: &str) -> Result<(), (usize, String)> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut open: Vec<(String, usize)> = Vec::new();
    loop {
        let before = reader.buffer_position() as usize;
        match reader.read_event() {
            Ok(Event::Start(tag)) => open.push((
                String::from_utf8_lossy(tag.name().as_ref()).into_owned(),
                line_of(text, before),
            )),
            Ok(Event::End(_)) => {
                open.pop();
            }
            Ok(Event::Eof) => break,
            Ok(_) => {}
            Err(e) => {
                let mut reason = e.to_string();
                if let Some((name, line)) = open.last() {
                    reason.push_str(&format!(" (inside `<{name}>`, opened on line {line})"));
                }
                return Err((line_of(text, reader.error_position() as usize), reason));
            }
        }
    }
    match open.pop() {
        Some((name, line)) => Err((line, format!("`<{name}>` is never closed"))),
        None => Ok(()),
    }
}

/// The values an error message quotes: inside `[...]`, backticks or double quotes.
fn quoted_values(message: &str) -> Vec<String> {
    let mut values = Vec::new();
    for (open, close) in [('[', ']'), ('`', '`'), ('"', '"')] {
        let mut rest = message;
        while let Some(start) = rest.find(open) {
            let after = &rest[start + open.len_utf8()..];
            let Some(end) = after.find(close) else {
                break;
            };
            let value = after[..end].trim();
            if !value.is_empty() {
                values.push(value.to_string());
            }
            rest = &after[end + close.len_utf8()..];
        }
    }
    values
}

/// The first line holding `value` as a whole attribute value or element text (a field name such
/// as `name` in "missing field `name`" is neither, and names no line).
fn line_holding(text: &str, value: &str) -> Option<usize> {
    let forms = [
        format!("=\"{value}\""),
        format!("='{value}'"),
        format!(">{value}<"),
    ];
    text.lines()
        .position(|l| {
            let tight = l.replace(" =", "=").replace("= ", "=");
            forms.iter().any(|f| tight.contains(f.as_str()))
        })
        .map(|i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROBOT: &str = concat!(
        "<?xml version=\"1.0\"?>\n",
        "<robot name=\"r\">\n",
        "  <link name=\"a\">\n",
        "    <collision>\n",
        "      <geometry><box size=\"0.1 0.1 0.1\"/></geometry>\n",
        "    </collision>\n",
        "  </link>\n",
        "</robot>\n",
    );

    #[test]
    fn a_well_formed_robot_reads() {
        assert_eq!(read_urdf(ROBOT).unwrap().links.len(), 1);
    }

    /// Each error on the line a reader finds by hand: a mismatched end tag (line 6), a tag never
    /// closed (the `<link>` of line 3), a box of two numbers (line 5).
    #[test]
    fn errors_name_the_line() {
        let mismatched = ROBOT.replace("</collision>", "</colision>");
        let err = read_urdf(&mismatched).unwrap_err();
        assert!(
            err.starts_with("line 6: not a readable URDF: not well-formed"),
            "{err}"
        );
        let unclosed = ROBOT.replace("  </link>\n", "");
        let err = read_urdf(&unclosed).unwrap_err();
        assert!(
            err.starts_with("line ") && err.contains("not well-formed XML"),
            "{err}"
        );
        let short = ROBOT.replace("0.1 0.1 0.1", "0.1 abc");
        let err = read_urdf(&short).unwrap_err();
        assert!(err.starts_with("line 5: not a readable URDF"), "{err}");
        // An `<origin>` left open on line 4 is found where `</collision>` meets it (line 6).
        let open = ROBOT.replace("<collision>", "<collision><origin xyz=\"0 0 0\">");
        let err = read_urdf(&open).unwrap_err();
        assert!(
            err.starts_with("line 6: not a readable URDF: not well-formed")
                && err.contains("opened on line 4"),
            "{err}"
        );
        // A missing attribute quotes only the field's name: no line is guessed.
        let nameless = ROBOT.replace("<link name=\"a\">", "<link>");
        let err = read_urdf(&nameless).unwrap_err();
        assert!(err.starts_with("not a readable URDF"), "{err}");
    }
}
