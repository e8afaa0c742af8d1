//! A reader of the VTK XML files this program writes ([`super::vtk_xml`]): `.vtu`, `.vti`
//! with raw appended data (zlib-compressed or not), their `.pvtu` / `.pvti` piece lists and
//! the `.pvd` collections. For the read-back tests and for tools; ParaView, VTK and pyvista
//! read the same files (`scripts/inspect_run.py`). It decodes what this program writes,
//! not every VTK file (no base64, no inline binary, no lz4 / lzma).

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use quick_xml::events::Event;

use super::vtk_xml::Values;
use crate::error::{Error, Result};

/// A data array read back, with the section it belongs to (`CellData`, `PointData`,
/// `Points`, `Cells`, or `PCellData` ... in a parallel file, where it has no values).
#[derive(Debug, Clone, PartialEq)]
pub struct ReadArray {
    /// Section of the file.
    pub section: String,
    /// Name.
    pub name: String,
    /// Values per tuple.
    pub components: usize,
    /// VTK type name.
    pub vtk_type: String,
    /// Values (None in a parallel file's array list).
    pub values: Option<Values>,
}

impl ReadArray {
    /// The values as f64 (integers converted).
    pub fn as_f64(&self) -> Vec<f64> {
        match &self.values {
            Some(Values::F32(v)) => v.iter().map(|&x| x as f64).collect(),
            Some(Values::F64(v)) => v.clone(),
            Some(Values::I32(v)) => v.iter().map(|&x| x as f64).collect(),
            Some(Values::I64(v)) => v.iter().map(|&x| x as f64).collect(),
            Some(Values::U8(v)) => v.iter().map(|&x| x as f64).collect(),
            None => Vec::new(),
        }
    }

    /// Number of tuples.
    pub fn tuples(&self) -> usize {
        self.values.as_ref().map_or(0, |v| v.len() / self.components.max(1))
    }
}

/// A VTK XML file read back.
#[derive(Debug, Clone, Default)]
pub struct VtkFile {
    /// `type` of `<VTKFile>` (`ImageData`, `UnstructuredGrid`, `PImageData`, ...).
    pub kind: String,
    /// Attributes of each element, by element name (the last one of a name wins, except
    /// `Piece`, kept in `pieces`).
    pub elements: BTreeMap<String, BTreeMap<String, String>>,
    /// Attributes of each `<Piece>` (`Extent`, `NumberOfPoints`, `Source`).
    pub pieces: Vec<BTreeMap<String, String>>,
    /// Attributes of each `<DataSet>` of a collection (`timestep`, `file`).
    pub datasets: Vec<BTreeMap<String, String>>,
    /// Data arrays in file order.
    pub arrays: Vec<ReadArray>,
    /// String arrays of the field data.
    pub field_strings: BTreeMap<String, Vec<String>>,
    /// Number arrays of the field data.
    pub field_numbers: BTreeMap<String, Vec<f64>>,
}

impl VtkFile {
    /// The array of `name` in `section`.
    pub fn array(&self, section: &str, name: &str) -> Option<&ReadArray> {
        self.arrays.iter().find(|a| a.section == section && a.name == name)
    }

    /// Names of the arrays of `section`, in order.
    pub fn names(&self, section: &str) -> Vec<&str> {
        self.arrays.iter().filter(|a| a.section == section).map(|a| a.name.as_str()).collect()
    }

    /// An integer list attribute (`Extent`, `WholeExtent`) of `element`.
    pub fn ints(&self, element: &str, attr: &str) -> Option<Vec<i64>> {
        self.elements.get(element)?.get(attr).map(|s| s.split_whitespace().filter_map(|t| t.parse().ok()).collect())
    }
}

fn bad(path: &Path, why: impl std::fmt::Display) -> Error {
    Error::Input(format!("VTK file {}: {why}", path.display()))
}

/// Read a VTK XML file written by this program.
pub fn read(path: &Path) -> Result<VtkFile> {
    let bytes = std::fs::read(path).map_err(|e| Error::Io(format!("reading {}", path.display()), e))?;
    let marker = b"<AppendedData encoding=\"raw\">";
    let (head, appended) = match bytes.windows(marker.len()).position(|w| w == marker) {
        Some(at) => {
            let rest = &bytes[at + marker.len()..];
            let us = rest.iter().position(|&b| b == b'_').ok_or_else(|| bad(path, "no '_' before the appended data"))?;
            (&bytes[..at], Some(&rest[us + 1..]))
        }
        None => (&bytes[..], None),
    };
    let mut f = VtkFile::default();
    let mut reader = quick_xml::Reader::from_reader(head);
    let mut stack: Vec<String> = Vec::new();
    let mut compressed = false;
    // the field-data array whose ASCII text comes next: (name, is string)
    let mut ascii: Option<(String, bool)> = None;
    let mut buf = Vec::new();
    loop {
        let ev = reader.read_event_into(&mut buf).map_err(|e| bad(path, e))?;
        let (start, empty) = match &ev {
            Event::Start(e) => (Some(e.clone()), false),
            Event::Empty(e) => (Some(e.clone()), true),
            _ => (None, false),
        };
        if let Some(e) = start {
            let name = String::from_utf8_lossy(e.name().as_ref()).to_string();
            let mut attrs = BTreeMap::new();
            for a in e.attributes().flatten() {
                let v = a.unescape_value().map_err(|err| bad(path, err))?.to_string();
                attrs.insert(String::from_utf8_lossy(a.key.as_ref()).to_string(), v);
            }
            let parent = stack.last().cloned().unwrap_or_default();
            match name.as_str() {
                "VTKFile" => {
                    f.kind = attrs.get("type").cloned().unwrap_or_default();
                    compressed = attrs.get("compressor").is_some_and(|c| c == "vtkZLibDataCompressor");
                    if attrs.get("header_type").is_some_and(|h| h != "UInt64") {
                        return Err(bad(path, "header_type is not UInt64"));
                    }
                }
                "Piece" => f.pieces.push(attrs.clone()),
                "DataSet" => f.datasets.push(attrs.clone()),
                "Array" | "DataArray" if parent == "FieldData" => {
                    ascii = Some((attrs.get("Name").cloned().unwrap_or_default(), attrs.get("type").is_some_and(|t| t == "String")));
                }
                "DataArray" | "PDataArray" => {
                    let components = attrs.get("NumberOfComponents").and_then(|c| c.parse().ok()).unwrap_or(1);
                    let vtk_type = attrs.get("type").cloned().unwrap_or_default();
                    let values = match (attrs.get("format").map(String::as_str), attrs.get("offset"), appended) {
                        (Some("appended"), Some(off), Some(data)) => {
                            let off: usize = off.parse().map_err(|_| bad(path, format!("offset {off}")))?;
                            Some(decode(path, &vtk_type, data.get(off..).ok_or_else(|| bad(path, "offset past the end"))?, compressed)?)
                        }
                        (Some(other), _, _) if name == "DataArray" => return Err(bad(path, format!("array format {other} is not read here"))),
                        _ => None,
                    };
                    f.arrays.push(ReadArray { section: parent, name: attrs.get("Name").cloned().unwrap_or_default(), components, vtk_type, values });
                }
                _ => {}
            }
            f.elements.insert(name.clone(), attrs);
            if !empty {
                stack.push(name);
            }
        } else {
            match ev {
                Event::End(_) => {
                    stack.pop();
                }
                Event::Text(t) => {
                    if let Some((name, is_string)) = ascii.take() {
                        let text = String::from_utf8_lossy(t.as_ref()).to_string();
                        if is_string {
                            let codes: Vec<u8> = text.split_whitespace().filter_map(|c| c.parse().ok()).collect();
                            let strings = codes.split(|&c| c == 0).filter(|s| !s.is_empty()).map(|s| String::from_utf8_lossy(s).to_string()).collect();
                            f.field_strings.insert(name, strings);
                        } else {
                            f.field_numbers.insert(name, text.split_whitespace().filter_map(|c| c.parse().ok()).collect());
                        }
                    }
                }
                Event::Eof => break,
                _ => {}
            }
        }
        buf.clear();
    }
    Ok(f)
}

/// Decode one record of the appended section (layout in [`super::vtk_xml`]).
fn decode(path: &Path, vtk_type: &str, data: &[u8], compressed: bool) -> Result<Values> {
    let u64_at = |k: usize| -> Result<usize> {
        data.get(8 * k..8 * k + 8).map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize).ok_or_else(|| bad(path, "record header past the end"))
    };
    let raw = if compressed {
        let (n, block, last) = (u64_at(0)?, u64_at(1)?, u64_at(2)?);
        let mut at = 8 * (3 + n);
        let mut out = Vec::with_capacity(n * block);
        for k in 0..n {
            let c = u64_at(3 + k)?;
            let z = data.get(at..at + c).ok_or_else(|| bad(path, "block past the end"))?;
            let before = out.len();
            flate2::read::ZlibDecoder::new(z).read_to_end(&mut out).map_err(|e| bad(path, format!("zlib block {k}: {e}")))?;
            let want = if k + 1 == n && last > 0 { last } else { block };
            if out.len() - before != want {
                return Err(bad(path, format!("block {k} holds {} bytes, its header says {want}", out.len() - before)));
            }
            at += c;
        }
        out
    } else {
        let len = u64_at(0)?;
        data.get(8..8 + len).ok_or_else(|| bad(path, "array past the end"))?.to_vec()
    };
    let cast = |size: usize| -> Result<()> {
        if raw.len() % size == 0 {
            Ok(())
        } else {
            Err(bad(path, format!("{} bytes is not a whole number of {vtk_type}", raw.len())))
        }
    };
    Ok(match vtk_type {
        "Float32" => {
            cast(4)?;
            Values::F32(raw.chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().expect("4"))).collect())
        }
        "Float64" => {
            cast(8)?;
            Values::F64(raw.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8"))).collect())
        }
        "Int32" => {
            cast(4)?;
            Values::I32(raw.chunks_exact(4).map(|b| i32::from_le_bytes(b.try_into().expect("4"))).collect())
        }
        "Int64" => {
            cast(8)?;
            Values::I64(raw.chunks_exact(8).map(|b| i64::from_le_bytes(b.try_into().expect("8"))).collect())
        }
        "UInt8" => Values::U8(raw),
        other => return Err(bad(path, format!("type {other} is not read here"))),
    })
}

/// The (time [s], file) entries of a `.pvd` collection.
pub fn read_pvd(path: &Path) -> Result<Vec<(f64, String)>> {
    let f = read(path)?;
    if f.kind != "Collection" {
        return Err(bad(path, format!("type {} is not Collection", f.kind)));
    }
    f.datasets
        .iter()
        .map(|d| {
            let t = d.get("timestep").and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| bad(path, "DataSet without a timestep"))?;
            let file = d.get("file").cloned().ok_or_else(|| bad(path, "DataSet without a file"))?;
            Ok((t, file))
        })
        .collect()
}
