//! The pieces of VTK's XML format shared by all writers: escaping, number formatting and
//! ASCII `DataArray` elements.

use super::Field;
use std::fmt;
use std::io::{self, Write};

/// The `VTKFile` header line attributes common to the dataset files.
pub(crate) const FILE_ATTRIBUTES: &str = r#"version="1.0" byte_order="LittleEndian" header_type="UInt64""#;

/// `s` with the five XML special characters replaced by entities (for attribute values).
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// Formats an `f64` in the shortest scientific form that reads back to the same value
/// (`1e-1`, `-2.5e0`), which C++ streams and `strtod` parse.
pub(crate) struct Real(pub f64);

impl fmt::Display for Real {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:e}", self.0)
    }
}

/// Writes one ASCII `DataArray` element of type `ty` (e.g. `Float64`, `Int64`, `UInt8`),
/// `per_line` values per line.
pub(crate) fn data_array<T: fmt::Display>(
    w: &mut dyn Write,
    indent: &str,
    ty: &str,
    name: &str,
    components: usize,
    per_line: usize,
    values: impl IntoIterator<Item = T>,
) -> io::Result<()> {
    writeln!(
        w,
        r#"{indent}<DataArray type="{ty}" Name="{}" NumberOfComponents="{components}" format="ascii">"#,
        escape(name)
    )?;
    let mut column = 0;
    for value in values {
        if column == 0 {
            write!(w, "{indent}  {value}")?;
        } else {
            write!(w, " {value}")?;
        }
        column += 1;
        if column == per_line {
            writeln!(w)?;
            column = 0;
        }
    }
    if column != 0 {
        writeln!(w)?;
    }
    writeln!(w, "{indent}</DataArray>")
}

/// Writes the `Points` element.
pub(crate) fn points(w: &mut dyn Write, indent: &str, points: &[[f64; 3]]) -> io::Result<()> {
    writeln!(w, "{indent}<Points>")?;
    let inner = format!("{indent}  ");
    data_array(
        w,
        &inner,
        "Float64",
        "Points",
        3,
        3,
        points.as_flattened().iter().map(|&v| Real(v)),
    )?;
    writeln!(w, "{indent}</Points>")
}

/// Writes a `PointData` or `CellData` element (`tag`) holding `fields`, one tuple per line.
pub(crate) fn fields(w: &mut dyn Write, indent: &str, tag: &str, fields: &[Field]) -> io::Result<()> {
    writeln!(w, "{indent}<{tag}>")?;
    let inner = format!("{indent}  ");
    for field in fields {
        let values = field.values().iter().map(|&v| Real(v));
        data_array(
            w,
            &inner,
            "Float64",
            field.name(),
            field.components(),
            field.components(),
            values,
        )?;
    }
    writeln!(w, "{indent}</{tag}>")
}

/// Writes the `connectivity` and `offsets` (end of each cell in `connectivity`) arrays,
/// the content of a `Cells`, `Verts` or `Polys` element.
pub(crate) fn connectivity(
    w: &mut dyn Write,
    indent: &str,
    connectivity: &[usize],
    offsets: &[usize],
) -> io::Result<()> {
    data_array(w, indent, "Int64", "connectivity", 1, 8, connectivity)?;
    data_array(w, indent, "Int64", "offsets", 1, 8, offsets)
}
