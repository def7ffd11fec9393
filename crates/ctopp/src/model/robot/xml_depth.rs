//! The URDF's nesting depth, checked before parsing: the XML parsers recurse per element
//! level, so a hostile depth would overflow the stack.

use crate::error::{Error, Result};

/// Deepest element nesting accepted: real URDFs nest about six levels (robot, link, visual,
/// geometry, mesh); the XML parsers recurse per level, so a hostile depth would overflow the
/// stack.
pub const MAX_XML_DEPTH: usize = 100;

/// Refuses XML nested deeper than [`MAX_XML_DEPTH`], with a streaming (non-recursive) read.
/// Malformed XML is left for the URDF parser to report.
pub fn check_xml_depth(text: &str) -> Result<()> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut depth = 0usize;
    loop {
        match reader.read_event() {
            Ok(Event::Start(_)) => {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    let read = text
                        .get(..reader.buffer_position() as usize)
                        .unwrap_or(text);
                    let line = read.matches('\n').count() + 1;
                    return Err(Error::Urdf {
                        at: "file".into(),
                        why: format!("nests elements more than {MAX_XML_DEPTH} levels deep (at line {line}); a URDF needs about six: is it the right file?"),
                    });
                }
            }
            Ok(Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(Event::Eof) | Err(_) => return Ok(()),
            Ok(_) => {}
        }
    }
}
