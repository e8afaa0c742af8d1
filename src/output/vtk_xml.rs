//! VTK XML files for large data, written by this program: binary appended data, each array
//! compressed with zlib in blocks (VTK's `vtkZLibDataCompressor` layout with a `UInt64`
//! header), field data with units and legends, and the parallel `.pvti` / `.pvtu` files
//! that list pieces.
//!
//! Layout of one compressed array in the appended section (VTK file format, "compressed
//! data"): the header `[n_blocks, block_size, last_block_size, c_1 .. c_n]` as `UInt64`
//! (`last_block_size` 0 when the last block is full), then the `n` zlib streams of `c_k`
//! bytes. Uncompressed (`compression = 0`): one `UInt64` byte count, then the raw bytes.
//!
//! Memory: the header of a file needs every array's offset, so each array is compressed
//! first (blocks in parallel) and only the compressed bytes are held; an array is never
//! turned into text, and the file is streamed to disk from those bytes.

use std::io::{self, Write};
use std::path::Path;

use rayon::prelude::*;

use crate::error::Result;

/// Uncompressed size of one zlib block [bytes].
pub const BLOCK_BYTES: usize = 1 << 18;

/// The values of one data array (little-endian in the file).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// `Float32`.
    F32(Vec<f32>),
    /// `Float64`.
    F64(Vec<f64>),
    /// `Int32`.
    I32(Vec<i32>),
    /// `Int64`.
    I64(Vec<i64>),
    /// `UInt8`.
    U8(Vec<u8>),
}

impl Values {
    /// The VTK type name.
    pub fn vtk_type(&self) -> &'static str {
        match self {
            Values::F32(_) => "Float32",
            Values::F64(_) => "Float64",
            Values::I32(_) => "Int32",
            Values::I64(_) => "Int64",
            Values::U8(_) => "UInt8",
        }
    }

    /// Number of scalar values.
    pub fn len(&self) -> usize {
        match self {
            Values::F32(v) => v.len(),
            Values::F64(v) => v.len(),
            Values::I32(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::U8(v) => v.len(),
        }
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values as little-endian bytes (this program runs on little-endian machines; the
    /// files say `byte_order="LittleEndian"`).
    fn bytes(&self) -> &[u8] {
        match self {
            Values::F32(v) => bytemuck::cast_slice(v),
            Values::F64(v) => bytemuck::cast_slice(v),
            Values::I32(v) => bytemuck::cast_slice(v),
            Values::I64(v) => bytemuck::cast_slice(v),
            Values::U8(v) => v,
        }
    }
}

/// Floating-point precision of written fields (`output.precision`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// 4-byte floats (about 7 digits): the default.
    #[default]
    F32,
    /// 8-byte floats, the solvers' own precision on the CPU path.
    F64,
}

impl Precision {
    /// `v` in this precision.
    pub fn values(self, v: Vec<f64>) -> Values {
        match self {
            Precision::F32 => Values::F32(v.into_iter().map(|x| x as f32).collect()),
            Precision::F64 => Values::F64(v),
        }
    }
}

/// One named data array with `components` values per tuple.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Name shown in ParaView.
    pub name: String,
    /// Values per tuple (1 scalar, 3 vector).
    pub components: usize,
    /// The values, tuple after tuple.
    pub values: Values,
}

impl Array {
    /// A named array.
    pub fn new(name: &str, components: usize, values: Values) -> Self {
        Self { name: name.to_string(), components, values }
    }
}

/// Field data of a file (data that belongs to the whole data set, not to points or cells):
/// strings such as units and legends, and numbers such as the time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FieldData {
    /// String arrays: (name, values).
    pub strings: Vec<(String, Vec<String>)>,
    /// Number arrays: (name, values).
    pub numbers: Vec<(String, Vec<f64>)>,
}

impl FieldData {
    /// Add a string array.
    pub fn strings(mut self, name: &str, values: &[&str]) -> Self {
        self.strings.push((name.to_string(), values.iter().map(|s| s.to_string()).collect()));
        self
    }

    /// Add a number array.
    pub fn numbers(mut self, name: &str, values: &[f64]) -> Self {
        self.numbers.push((name.to_string(), values.to_vec()));
        self
    }

    /// The XML of the `<FieldData>` element (ASCII: it is small; strings as VTK writes
    /// them, character codes each ended by 0).
    fn xml(&self, indent: &str) -> String {
        if self.strings.is_empty() && self.numbers.is_empty() {
            return String::new();
        }
        let mut s = format!("{indent}<FieldData>\n");
        for (name, values) in &self.strings {
            let codes: Vec<String> =
                values.iter().map(|v| v.bytes().map(|b| b.to_string()).chain(std::iter::once("0".into())).collect::<Vec<_>>().join(" ")).collect();
            s.push_str(&format!(
                "{indent}  <Array type=\"String\" Name=\"{}\" NumberOfTuples=\"{}\" format=\"ascii\">\n{indent}    {}\n{indent}  </Array>\n",
                escape(name),
                values.len(),
                codes.join(" ")
            ));
        }
        for (name, values) in &self.numbers {
            let v: Vec<String> = values.iter().map(|x| format!("{x:e}")).collect();
            s.push_str(&format!(
                "{indent}  <DataArray type=\"Float64\" Name=\"{}\" NumberOfTuples=\"{}\" format=\"ascii\">\n{indent}    {}\n{indent}  </DataArray>\n",
                escape(name),
                values.len(),
                v.join(" ")
            ));
        }
        s.push_str(&format!("{indent}</FieldData>\n"));
        s
    }
}

/// zlib level of the appended data (`output.compression`): 0 writes raw bytes, 1 (the
/// default) is the fastest, 9 the smallest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Compression(pub u32);

impl Compression {
    /// The `compressor` attribute of the file header.
    fn attribute(self) -> &'static str {
        if self.0 == 0 {
            ""
        } else {
            " compressor=\"vtkZLibDataCompressor\""
        }
    }

    /// The appended-section record of `bytes`: header and (compressed) data.
    pub fn encode(self, bytes: &[u8]) -> Vec<u8> {
        if self.0 == 0 {
            let mut out = Vec::with_capacity(8 + bytes.len());
            out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
            out.extend_from_slice(bytes);
            return out;
        }
        let level = flate2::Compression::new(self.0.min(9));
        let blocks: Vec<Vec<u8>> = bytes
            .par_chunks(BLOCK_BYTES)
            .map(|b| {
                let mut z = flate2::write::ZlibEncoder::new(Vec::with_capacity(b.len() / 4 + 64), level);
                z.write_all(b).expect("compress into memory");
                z.finish().expect("compress into memory")
            })
            .collect();
        let last = bytes.len() % BLOCK_BYTES;
        let mut out = Vec::with_capacity(8 * (3 + blocks.len()) + blocks.iter().map(|b| b.len()).sum::<usize>());
        for h in [blocks.len() as u64, BLOCK_BYTES as u64, last as u64] {
            out.extend_from_slice(&h.to_le_bytes());
        }
        for b in &blocks {
            out.extend_from_slice(&(b.len() as u64).to_le_bytes());
        }
        for b in &blocks {
            out.extend_from_slice(b);
        }
        out
    }
}

impl Default for Compression {
    fn default() -> Self {
        Compression(1)
    }
}

/// Escape the characters XML attributes cannot hold.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('"', "&quot;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The appended section being assembled: the encoded arrays and their offsets.
struct Appended {
    records: Vec<Vec<u8>>,
    offset: u64,
    compression: Compression,
}

impl Appended {
    fn new(compression: Compression) -> Self {
        Self { records: Vec::new(), offset: 0, compression }
    }

    /// Encode `a` and return its `<DataArray>` tag.
    fn array(&mut self, a: &Array, indent: &str) -> String {
        let rec = self.compression.encode(a.values.bytes());
        let tag = format!(
            "{indent}<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>\n",
            a.values.vtk_type(),
            escape(&a.name),
            a.components,
            self.offset
        );
        self.offset += rec.len() as u64;
        self.records.push(rec);
        tag
    }

    /// Write the head, the appended section and the end of the file.
    fn write(&self, w: &mut impl Write, head: &str) -> io::Result<()> {
        w.write_all(head.as_bytes())?;
        w.write_all(APPENDED_START)?;
        for r in &self.records {
            w.write_all(r)?;
        }
        w.write_all(APPENDED_END)
    }

    /// Size of the file [`Appended::write`] writes [bytes].
    fn file_bytes(&self, head: &str) -> u64 {
        (head.len() + APPENDED_START.len() + APPENDED_END.len()) as u64 + self.offset
    }
}

const APPENDED_START: &[u8] = b"  <AppendedData encoding=\"raw\">\n   _";
const APPENDED_END: &[u8] = b"\n  </AppendedData>\n</VTKFile>\n";

/// The `<VTKFile>` opening line of a file of `kind`.
fn file_header(kind: &str, compression: Compression) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"{}>\n",
        compression.attribute()
    )
}

/// An extent `x0 x1 y0 y1 z0 z1` in points (a piece of `n` cells along an axis spans
/// `n + 1` points).
pub type Extent = [[usize; 2]; 3];

fn extent_text(e: &Extent) -> String {
    format!("{} {} {} {} {} {}", e[0][0], e[0][1], e[1][0], e[1][1], e[2][0], e[2][1])
}

/// Geometry of a `.vti`: the whole extent, origin [m] and spacing [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Image {
    /// Extent of the whole image (all pieces), in points.
    pub whole: Extent,
    /// Origin [m].
    pub origin: [f64; 3],
    /// Spacing [m].
    pub spacing: f64,
}

impl Image {
    fn attributes(&self, whole: &Extent) -> String {
        let o = self.origin;
        format!("WholeExtent=\"{}\" Origin=\"{:e} {:e} {:e}\" Spacing=\"{:e} {:e} {:e}\"", extent_text(whole), o[0], o[1], o[2], self.spacing, self.spacing, self.spacing)
    }
}

/// Write a `.vti` (image data) of one piece with `extent` (within `image.whole`) and its
/// cell arrays, atomically; returns the file's size [bytes].
pub fn write_vti(path: &Path, image: &Image, extent: &Extent, field: &FieldData, cells: &[Array], compression: Compression) -> Result<u64> {
    let mut app = Appended::new(compression);
    let mut head = file_header("ImageData", compression);
    head.push_str(&format!("  <ImageData {}>\n", image.attributes(extent)));
    head.push_str(&field.xml("    "));
    head.push_str(&format!("    <Piece Extent=\"{}\">\n      <CellData>\n", extent_text(extent)));
    for a in cells {
        head.push_str(&app.array(a, "        "));
    }
    head.push_str("      </CellData>\n    </Piece>\n  </ImageData>\n");
    super::atomic::write_file(path, |w| app.write(w, &head))?;
    Ok(app.file_bytes(&head))
}

/// The name, type and components of each array of a parallel file.
fn p_arrays(arrays: &[Array], tag: &str, indent: &str) -> String {
    arrays
        .iter()
        .map(|a| format!("{indent}<{tag} type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n", a.values.vtk_type(), escape(&a.name), a.components))
        .collect()
}

/// Write a `.pvti` listing `pieces` (extent, file relative to the `.pvti`) of one image;
/// `cells` gives the arrays' names and types (values are not read). Returns its size [bytes].
pub fn write_pvti(path: &Path, image: &Image, whole: &Extent, field: &FieldData, cells: &[Array], pieces: &[(Extent, String)]) -> Result<u64> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"PImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    s.push_str(&format!("  <PImageData GhostLevel=\"0\" {}>\n", image.attributes(whole)));
    s.push_str(&field.xml("    "));
    s.push_str("    <PCellData>\n");
    s.push_str(&p_arrays(cells, "PDataArray", "      "));
    s.push_str("    </PCellData>\n");
    for (e, f) in pieces {
        s.push_str(&format!("    <Piece Extent=\"{}\" Source=\"{}\"/>\n", extent_text(e), escape(f)));
    }
    s.push_str("  </PImageData>\n</VTKFile>\n");
    super::atomic::write_bytes(path, s.as_bytes())?;
    Ok(s.len() as u64)
}

/// Write a `.vtu` of points (one vertex cell each) with point arrays, atomically.
/// `points` holds 3 values per point. Returns the file's size [bytes].
pub fn write_points_vtu(path: &Path, points: &Values, field: &FieldData, arrays: &[Array], compression: Compression) -> Result<u64> {
    let n = points.len() / 3;
    let mut app = Appended::new(compression);
    let mut head = file_header("UnstructuredGrid", compression);
    head.push_str("  <UnstructuredGrid>\n");
    head.push_str(&field.xml("    "));
    head.push_str(&format!("    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n      <PointData>\n"));
    for a in arrays {
        head.push_str(&app.array(a, "        "));
    }
    head.push_str("      </PointData>\n      <Points>\n");
    head.push_str(&app.array(&Array::new("Points", 3, points.clone()), "        "));
    head.push_str("      </Points>\n      <Cells>\n");
    let ids: Vec<i64> = (0..n as i64).collect();
    head.push_str(&app.array(&Array::new("connectivity", 1, Values::I64(ids)), "        "));
    head.push_str(&app.array(&Array::new("offsets", 1, Values::I64((1..=n as i64).collect())), "        "));
    head.push_str(&app.array(&Array::new("types", 1, Values::U8(vec![1; n])), "        "));
    head.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
    super::atomic::write_file(path, |w| app.write(w, &head))?;
    Ok(app.file_bytes(&head))
}

/// Write a `.pvtu` listing piece files (relative to the `.pvtu`); `points` and `arrays`
/// give the types and names (values are not read). Returns its size [bytes].
pub fn write_pvtu(path: &Path, points: &Values, field: &FieldData, arrays: &[Array], pieces: &[String]) -> Result<u64> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
    s.push_str("  <PUnstructuredGrid GhostLevel=\"0\">\n");
    s.push_str(&field.xml("    "));
    s.push_str("    <PPointData>\n");
    s.push_str(&p_arrays(arrays, "PDataArray", "      "));
    s.push_str("    </PPointData>\n    <PPoints>\n");
    s.push_str(&format!("      <PDataArray type=\"{}\" Name=\"Points\" NumberOfComponents=\"3\"/>\n", points.vtk_type()));
    s.push_str("    </PPoints>\n");
    for f in pieces {
        s.push_str(&format!("    <Piece Source=\"{}\"/>\n", escape(f)));
    }
    s.push_str("  </PUnstructuredGrid>\n</VTKFile>\n");
    super::atomic::write_bytes(path, s.as_bytes())?;
    Ok(s.len() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    /// Decode a compressed record back (the layout of the module doc).
    fn decode(rec: &[u8]) -> Vec<u8> {
        let u = |k: usize| u64::from_le_bytes(rec[8 * k..8 * k + 8].try_into().unwrap()) as usize;
        let (n, bs, last) = (u(0), u(1), u(2));
        let mut at = 8 * (3 + n);
        let mut out = Vec::new();
        for k in 0..n {
            let c = u(3 + k);
            let mut d = Vec::new();
            flate2::read::ZlibDecoder::new(&rec[at..at + c]).read_to_end(&mut d).unwrap();
            let want = if k + 1 == n && last > 0 { last } else { bs };
            assert_eq!(d.len(), want, "block {k} size");
            out.extend(d);
            at += c;
        }
        assert_eq!(at, rec.len());
        out
    }

    #[test]
    fn compressed_records_decode_to_the_bytes() {
        for n in [0usize, 1, BLOCK_BYTES, BLOCK_BYTES + 3, 3 * BLOCK_BYTES] {
            let bytes: Vec<u8> = (0..n).map(|i| (i * 7 % 251) as u8).collect();
            assert_eq!(decode(&Compression(1).encode(&bytes)), bytes, "{n} bytes");
            let raw = Compression(0).encode(&bytes);
            assert_eq!(u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize, n);
            assert_eq!(&raw[8..], &bytes[..]);
        }
    }

    #[test]
    fn strings_are_character_codes_ended_by_zero() {
        let f = FieldData::default().strings("legend", &["0 gas", "1"]);
        assert!(f.xml("").contains("48 32 103 97 115 0 49 0"), "{}", f.xml(""));
    }
}
