//! A small XML tag scanner that records where each element is.
//!
//! urdf-rs reports what is wrong but rarely where; this pass finds every element's line
//! and attributes so URDF errors can name the element and its line, and it reports
//! malformed XML (unclosed or mismatched tags, unterminated quotes) with a position.

/// One start tag.
#[derive(Debug, Clone)]
pub(crate) struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    /// 1-based line of the `<`.
    pub line: usize,
    /// Index of the enclosing element, `None` for the document root.
    pub parent: Option<usize>,
}

impl Element {
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

pub(crate) struct Scan {
    pub elements: Vec<Element>,
}

impl Scan {
    /// Direct children of the document root with the given tag name (e.g. `joint`).
    pub fn top_level<'a>(&'a self, tag: &'a str) -> impl Iterator<Item = (usize, &'a Element)> {
        self.elements
            .iter()
            .enumerate()
            .filter(move |(_, e)| e.name == tag && e.parent == Some(0))
    }

    /// The line of the top-level `<tag name="name">` element.
    #[cfg(test)]
    pub fn line_of(&self, tag: &str, name: &str) -> Option<usize> {
        self.top_level(tag)
            .find(|(_, e)| e.attr("name") == Some(name))
            .map(|(_, e)| e.line)
    }

    pub fn children(&self, parent: usize) -> impl Iterator<Item = &Element> {
        self.elements
            .iter()
            .filter(move |e| e.parent == Some(parent))
    }

    /// The top-level element containing element `i` (or `i` itself).
    pub fn top_ancestor(&self, mut i: usize) -> usize {
        while let Some(p) = self.elements[i].parent {
            if p == 0 {
                return i;
            }
            i = p;
        }
        i
    }
}

pub(crate) fn scan(text: &str) -> Result<Scan, String> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut line = 1;
    let mut elements: Vec<Element> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut roots = 0;
    // Advances `i` to just past `pat`, counting lines; error if `pat` never appears.
    let skip_past =
        |i: &mut usize, line: &mut usize, pat: &str, what: &str| -> Result<(), String> {
            let start_line = *line;
            match text[*i..].find(pat) {
                Some(off) => {
                    *line += text[*i..*i + off].matches('\n').count();
                    *i += off + pat.len();
                    Ok(())
                }
                None => Err(format!("line {start_line}: unterminated {what}")),
            }
        };
    while i < b.len() {
        if b[i] == b'\n' {
            line += 1;
            i += 1;
            continue;
        }
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &text[i..];
        if rest.starts_with("<!--") {
            i += 4;
            skip_past(&mut i, &mut line, "-->", "comment")?;
        } else if rest.starts_with("<![CDATA[") {
            i += 9;
            skip_past(&mut i, &mut line, "]]>", "CDATA section")?;
        } else if rest.starts_with("<?") {
            i += 2;
            skip_past(&mut i, &mut line, "?>", "processing instruction")?;
        } else if rest.starts_with("<!") {
            i += 2;
            skip_past(&mut i, &mut line, ">", "declaration")?;
        } else if rest.starts_with("</") {
            let tag_line = line;
            i += 2;
            let name = read_name(b, &mut i);
            while i < b.len() && b[i].is_ascii_whitespace() {
                if b[i] == b'\n' {
                    line += 1;
                }
                i += 1;
            }
            if i >= b.len() || b[i] != b'>' {
                return Err(format!(
                    "line {tag_line}: end tag </{name}> is not closed by '>'"
                ));
            }
            i += 1;
            match stack.pop() {
                Some(open) if elements[open].name == name => {}
                Some(open) => {
                    return Err(format!(
                        "line {tag_line}: end tag </{name}> does not match <{}> opened at line {}",
                        elements[open].name, elements[open].line
                    ));
                }
                None => {
                    return Err(format!(
                        "line {tag_line}: end tag </{name}> without a start tag"
                    ));
                }
            }
        } else {
            let tag_line = line;
            i += 1;
            let name = read_name(b, &mut i);
            if name.is_empty() {
                return Err(format!("line {tag_line}: '<' not followed by a tag name"));
            }
            let mut attrs = Vec::new();
            let self_closing;
            loop {
                while i < b.len() && b[i].is_ascii_whitespace() {
                    if b[i] == b'\n' {
                        line += 1;
                    }
                    i += 1;
                }
                if i >= b.len() {
                    return Err(format!(
                        "line {tag_line}: start tag <{name}> is never closed by '>'"
                    ));
                }
                if b[i] == b'>' {
                    i += 1;
                    self_closing = false;
                    break;
                }
                if b[i] == b'/' {
                    if b.get(i + 1) == Some(&b'>') {
                        i += 2;
                        self_closing = true;
                        break;
                    }
                    return Err(format!("line {line}: stray '/' in <{name}>"));
                }
                let attr = read_name(b, &mut i);
                if attr.is_empty() {
                    return Err(format!(
                        "line {line}: unexpected character '{}' in <{name}>",
                        b[i] as char
                    ));
                }
                while i < b.len() && b[i].is_ascii_whitespace() {
                    i += 1;
                }
                if i >= b.len() || b[i] != b'=' {
                    return Err(format!(
                        "line {line}: attribute '{attr}' of <{name}> has no '=' value"
                    ));
                }
                i += 1;
                while i < b.len() && b[i].is_ascii_whitespace() {
                    i += 1;
                }
                let quote = b.get(i).copied();
                if quote != Some(b'"') && quote != Some(b'\'') {
                    return Err(format!(
                        "line {line}: attribute '{attr}' of <{name}> is not quoted"
                    ));
                }
                let q = quote.unwrap_or(b'"') as char;
                i += 1;
                match text[i..].find(q) {
                    Some(off) => {
                        let value = &text[i..i + off];
                        line += value.matches('\n').count();
                        attrs.push((attr, value.to_string()));
                        i += off + 1;
                    }
                    None => {
                        return Err(format!(
                            "line {line}: attribute '{attr}' of <{name}> has an unterminated value"
                        ));
                    }
                }
            }
            let parent = stack.last().copied();
            if parent.is_none() {
                roots += 1;
                if roots > 1 {
                    return Err(format!(
                        "line {tag_line}: second top-level element <{name}> (a URDF has one <robot>)"
                    ));
                }
            }
            elements.push(Element {
                name,
                attrs,
                line: tag_line,
                parent,
            });
            if !self_closing {
                stack.push(elements.len() - 1);
            }
        }
    }
    if let Some(&open) = stack.last() {
        return Err(format!(
            "element <{}> opened at line {} is never closed",
            elements[open].name, elements[open].line
        ));
    }
    if elements.is_empty() {
        return Err("no XML element found".to_string());
    }
    Ok(Scan { elements })
}

fn read_name(b: &[u8], i: &mut usize) -> String {
    let start = *i;
    while *i < b.len() {
        let c = b[*i];
        if c.is_ascii_alphanumeric() || matches!(c, b'_' | b'-' | b'.' | b':') || c >= 0x80 {
            *i += 1;
        } else {
            break;
        }
    }
    String::from_utf8_lossy(&b[start..*i]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_lines_and_attributes() {
        let s = scan("<robot name='r'>\n<!-- <joint> -->\n<link name=\"a\"/>\n<joint name='j' type='fixed'>\n<parent link='a'/></joint></robot>")
            .unwrap();
        assert_eq!(s.line_of("link", "a"), Some(3));
        assert_eq!(s.line_of("joint", "j"), Some(4));
        let (ji, _) = s.top_level("joint").next().unwrap();
        assert_eq!(s.children(ji).next().unwrap().attr("link"), Some("a"));
    }

    #[test]
    fn reports_mismatched_and_unclosed_tags() {
        let e = scan("<robot>\n<link name='a'>\n</joint></robot>")
            .err()
            .unwrap();
        assert!(
            e.contains("line 3") && e.contains("</joint>") && e.contains("<link>"),
            "{e}"
        );
        let e = scan("<robot>\n<link name='a'>\n").err().unwrap();
        assert!(e.contains("<link> opened at line 2"), "{e}");
        let e = scan("<robot>\n<link name='a/>\n</robot>").err().unwrap();
        assert!(e.contains("unterminated"), "{e}");
    }
}
