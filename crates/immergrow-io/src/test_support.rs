//! Test helpers: a minimal XML parser that checks well-formedness, and scratch directories.

use std::path::{Path, PathBuf};

/// An XML element with its attributes, children and text content.
#[derive(Debug)]
pub(crate) struct Element {
    pub name: String,
    pub attributes: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub text: String,
}

impl Element {
    /// The value of attribute `key`.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attributes.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// The first child named `name`.
    pub fn child(&self, name: &str) -> &Element {
        self.children
            .iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("<{}> has no child <{name}>", self.name))
    }

    /// The child `DataArray` named `name`.
    pub fn array(&self, name: &str) -> &Element {
        self.children
            .iter()
            .find(|c| c.name == "DataArray" && c.attr("Name") == Some(name))
            .unwrap_or_else(|| panic!("<{}> has no DataArray {name}", self.name))
    }

    /// The whitespace-separated numbers of the text content.
    pub fn numbers(&self) -> Vec<f64> {
        self.text
            .split_whitespace()
            .map(|t| t.parse().unwrap_or_else(|_| panic!("not a number: {t}")))
            .collect()
    }

    /// An attribute parsed as an integer.
    pub fn count(&self, key: &str) -> usize {
        self.attr(key)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("attribute {key}"))
    }
}

/// Parses a document: optional `<?...?>` prolog, one root element, nothing else.
pub(crate) fn parse(xml: &str) -> Result<Element, String> {
    let mut rest = xml.trim_start();
    if let Some(after) = rest.strip_prefix("<?") {
        let end = after.find("?>").ok_or("unterminated prolog")?;
        rest = after[end + 2..].trim_start();
    }
    let (root, rest) = element(rest)?;
    if !rest.trim().is_empty() {
        return Err(format!(
            "content after the root element: {:?}",
            &rest[..rest.len().min(40)]
        ));
    }
    Ok(root)
}

/// Parses one element starting at `<`; returns it and the remaining input.
fn element(input: &str) -> Result<(Element, &str), String> {
    let mut rest = input.strip_prefix('<').ok_or("element expected")?;
    let name_end = rest
        .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
        .ok_or("unterminated tag")?;
    let name = rest[..name_end].to_string();
    if name.is_empty() {
        return Err("empty tag name".into());
    }
    rest = &rest[name_end..];
    let mut attributes = Vec::new();
    loop {
        rest = rest.trim_start();
        if let Some(after) = rest.strip_prefix("/>") {
            let e = Element {
                name,
                attributes,
                children: Vec::new(),
                text: String::new(),
            };
            return Ok((e, after));
        }
        if let Some(after) = rest.strip_prefix('>') {
            rest = after;
            break;
        }
        let eq = rest.find('=').ok_or("attribute without value")?;
        let key = rest[..eq].trim().to_string();
        let after = rest[eq + 1..]
            .trim_start()
            .strip_prefix('"')
            .ok_or("unquoted attribute")?;
        let close = after.find('"').ok_or("unterminated attribute")?;
        let value = &after[..close];
        if value.contains('<') {
            return Err(format!("raw < in attribute {key}"));
        }
        if attributes.iter().any(|(k, _)| *k == key) {
            return Err(format!("duplicate attribute {key}"));
        }
        attributes.push((key, unescape(value)?));
        rest = &after[close + 1..];
    }
    let mut children = Vec::new();
    let mut text = String::new();
    loop {
        let lt = rest.find('<').ok_or_else(|| format!("<{name}> not closed"))?;
        text.push_str(&rest[..lt]);
        rest = &rest[lt..];
        if let Some(after) = rest.strip_prefix("</") {
            let gt = after.find('>').ok_or("unterminated end tag")?;
            if after[..gt].trim() != name {
                return Err(format!("<{name}> closed by </{}>", &after[..gt]));
            }
            let e = Element {
                name,
                attributes,
                children,
                text: unescape(&text)?,
            };
            return Ok((e, &after[gt + 1..]));
        }
        let (child, after) = element(rest)?;
        children.push(child);
        rest = after;
    }
}

/// Replaces the five predefined entities; any other `&` is an error.
fn unescape(s: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = s;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        let semi = rest[amp..].find(';').ok_or("unterminated entity")? + amp;
        out.push(match &rest[amp + 1..semi] {
            "amp" => '&',
            "lt" => '<',
            "gt" => '>',
            "quot" => '"',
            "apos" => '\'',
            other => return Err(format!("unknown entity &{other};")),
        });
        rest = &rest[semi + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// A fresh, empty directory under the system's temporary directory, removed on drop.
pub(crate) struct TestDir(PathBuf);

impl TestDir {
    pub fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("immergrow-io-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    /// The names of the files in the directory, sorted.
    pub fn files(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// Parses the file `name` in the directory.
    pub fn parse(&self, name: &str) -> Element {
        let text = std::fs::read_to_string(self.0.join(name)).unwrap();
        parse(&text).unwrap_or_else(|e| panic!("{name} is not well-formed: {e}"))
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn the_parser_rejects_malformed_documents() {
    for bad in [
        "<a>",
        "<a></b>",
        "<a x=1/>",
        "<a/><b/>",
        "<a>&foo;</a>",
        r#"<a x="1" x="2"/>"#,
    ] {
        assert!(parse(bad).is_err(), "{bad}");
    }
    let e = parse(r#"<?xml version="1.0"?><a k="&lt;&amp;"><b/>1 2</a>"#).unwrap();
    assert_eq!(e.attr("k"), Some("<&"));
    assert_eq!(e.children.len(), 1);
    assert_eq!(e.numbers(), vec![1.0, 2.0]);
}
